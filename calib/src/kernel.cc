// SPDX-License-Identifier: MIT
#include "twincal/calib/kernel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace twincal::calib {
namespace {

constexpr double kSqrt5 = 2.2360679774997896964;
constexpr Eigen::Index kCrossBlock = 192;  // columns of A per block in CrossInto

// y[i] = exp(x[i]) for -708 <= x[i] <= 0, within 2 ulp: Cody-Waite reduction by ln 2 and a
// degree-13 Taylor polynomial (remainder below 1e-17 on |r| <= ln2 / 2), scaled by 2^k built
// in the exponent bits. A plain loop the compiler vectorises; target_clones adds an AVX2
// build (4 doubles per instruction, against Eigen's SSE2 exp with 2 and no 64-bit integer
// conversion: 2.2 ms -> 0.9 ms for 180k values). No FMA in either build, so both give the
// same bits.
inline void ExpNonPositiveImpl(const double* __restrict x, double* __restrict y, Eigen::Index n) {
  constexpr double kLog2e = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52: rounds to an integer in the low bits
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = x[i] * kLog2e + kShift;
    const double k = t - kShift;
    const double r = (x[i] - k * kLn2Hi) - k * kLn2Lo;
    double p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    std::uint64_t bits;
    std::memcpy(&bits, &t, sizeof bits);
    const std::uint64_t scale_bits = (bits + 1023) << 52;  // 2^k for -1022 <= k <= 0
    double scale;
    std::memcpy(&scale, &scale_bits, sizeof scale);
    y[i] = p * scale;
  }
}

__attribute__((target_clones("avx2", "default"))) void ExpNonPositive(const double* x, double* y,
                                                                      Eigen::Index n) {
  ExpNonPositiveImpl(x, y, n);
}

// exp of the non-positive arguments in x (clamped at -708, where exp is 3e-308) into y.
void ExpClamped(Eigen::ArrayXd& x, Eigen::ArrayXd& y, Eigen::Index n) {
  x.head(n) = x.head(n).max(-708.0);
  ExpNonPositive(x.data(), y.data(), n);
}

// exp(x) element-wise for x <= 0 (clamped at -708), by ExpNonPositive: every kernel value
// (Gram, cross, single pair, gradient factor) takes its exponential from the same code.
Eigen::ArrayXd ExpOfNonPositive(Eigen::ArrayXd x) {
  Eigen::ArrayXd y(x.size());
  ExpClamped(x, y, x.size());
  return y;
}

// r2(0:w) = sum_k (XsT(:, k) - inv_l_k x_k)^2 over the dimensions in their order, for the w
// scaled points in the rows of XsT (w x d) and the point x (d, unscaled).
void ScaledSquaredDistances(const Eigen::Ref<const Eigen::MatrixXd>& XsT,
                            const Eigen::VectorXd& inv_l,
                            const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::ArrayXd* r2) {
  auto r = r2->head(XsT.rows());
  r.setZero();
  for (Eigen::Index k = 0; k < XsT.cols(); ++k) {
    const double b = inv_l(k) * x(k);
    r += (XsT.col(k).array() - b).square();
  }
}

// The kernel profile at unit signal variance of r2(0:n) into prof(0:n); r2 and arg are
// overwritten (scratch), all three hold at least n values.
void ProfileInto(KernelType type, Eigen::Index n, Eigen::ArrayXd* r2, Eigen::ArrayXd* arg,
                 Eigen::ArrayXd* prof) {
  auto r = r2->head(n);
  if (type == KernelType::kSquaredExponential) {
    arg->head(n) = -0.5 * r;
    ExpClamped(*arg, *prof, n);
    return;
  }
  r = (5.0 * r).sqrt();  // s
  arg->head(n) = -r;
  ExpClamped(*arg, *prof, n);
  auto p = prof->head(n);
  p = (1.0 + r + r.square() * (1.0 / 3.0)) * p;
}

// Kernel profile at unit signal variance as a function of r2 (element-wise).
Eigen::ArrayXd Profile(KernelType type, Eigen::ArrayXd r2) {
  const Eigen::Index n = r2.size();
  Eigen::ArrayXd arg(n), prof(n);
  ProfileInto(type, n, &r2, &arg, &prof);
  return prof;
}

// h(r2) with dk/dlog l_k = sf^2 h(r2) D_k, D_k = (x_k - x'_k)^2 / l_k^2.
Eigen::ArrayXd LengthscaleFactor(KernelType type, const Eigen::ArrayXd& r2) {
  if (type == KernelType::kSquaredExponential) return ExpOfNonPositive(-0.5 * r2);
  const Eigen::ArrayXd s = (5.0 * r2).sqrt();
  return (5.0 / 3.0) * (1.0 + s) * ExpOfNonPositive(-s);
}

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

}  // namespace

Kernel::Kernel(KernelType type, int input_dim, bool ard)
    : type_(type), input_dim_(input_dim), ard_(ard) {
  if (input_dim < 1) {
    throw std::invalid_argument("Kernel: input_dim must be >= 1, got " + std::to_string(input_dim));
  }
  log_params_ = Eigen::VectorXd::Zero(num_params());
  log_params_(noise_index()) = std::log(0.1);
  Refresh();
}

void Kernel::set_log_params(const Eigen::VectorXd& theta) {
  if (theta.size() != num_params()) {
    throw std::invalid_argument("Kernel::set_log_params: expected " + std::to_string(num_params()) +
                                " values, got " + std::to_string(theta.size()));
  }
  if (!theta.allFinite()) {
    throw std::invalid_argument("Kernel::set_log_params: non-finite log-hyperparameter");
  }
  log_params_ = theta;
  Refresh();
}

void Kernel::Refresh() {
  inv_lengthscales_.resize(input_dim_);
  for (int k = 0; k < input_dim_; ++k) {
    inv_lengthscales_(k) = std::exp(-log_params_(ard_ ? k : 0));
  }
  signal_variance_ = std::exp(2.0 * log_params_(signal_index()));
  noise_variance_ = std::exp(2.0 * log_params_(noise_index()));
}

double Kernel::lengthscale(int k) const {
  if (k < 0 || k >= input_dim_) {
    throw std::invalid_argument("Kernel::lengthscale: dimension " + std::to_string(k) +
                                " outside [0, " + std::to_string(input_dim_) + ")");
  }
  return 1.0 / inv_lengthscales_(k);
}

void Kernel::SetLengthscale(double l) {
  if (!(l > 0.0) || !std::isfinite(l)) {
    throw std::invalid_argument("Kernel::SetLengthscale: expected l > 0, got " + std::to_string(l));
  }
  log_params_.head(num_lengthscales()).setConstant(std::log(l));
  Refresh();
}

void Kernel::SetLengthscales(const Eigen::VectorXd& l) {
  if (l.size() != num_lengthscales() || !(l.array() > 0.0).all() || !l.allFinite()) {
    throw std::invalid_argument("Kernel::SetLengthscales: expected " +
                                std::to_string(num_lengthscales()) +
                                " positive lengthscales, got " + std::to_string(l.size()));
  }
  log_params_.head(num_lengthscales()) = l.array().log().matrix();
  Refresh();
}

void Kernel::SetSignalStd(double sf) {
  if (!(sf > 0.0) || !std::isfinite(sf)) {
    throw std::invalid_argument("Kernel::SetSignalStd: expected sf > 0, got " + std::to_string(sf));
  }
  log_params_(signal_index()) = std::log(sf);
  Refresh();
}

void Kernel::SetNoiseStd(double sn) {
  if (!(sn > 0.0) || !std::isfinite(sn)) {
    throw std::invalid_argument("Kernel::SetNoiseStd: expected sn > 0, got " + std::to_string(sn));
  }
  log_params_(noise_index()) = std::log(sn);
  Refresh();
}

void Kernel::CheckInputs(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* what) const {
  if (A.rows() != input_dim_) {
    throw std::invalid_argument(std::string("Kernel::") + what + ": inputs must be " +
                                std::to_string(input_dim_) + " x N (one column per q), got " +
                                Size(A.rows(), A.cols()));
  }
}

double Kernel::Eval(const Eigen::Ref<const Eigen::VectorXd>& a,
                    const Eigen::Ref<const Eigen::VectorXd>& b) const {
  if (a.size() != input_dim_ || b.size() != input_dim_) {
    throw std::invalid_argument("Kernel::Eval: expected two vectors of size " +
                                std::to_string(input_dim_) + ", got " + std::to_string(a.size()) +
                                " and " + std::to_string(b.size()));
  }
  Eigen::ArrayXd r2(1);
  r2(0) = ((a - b).array() * inv_lengthscales_.array()).square().sum();
  return signal_variance_ * Profile(type_, r2)(0);
}

Eigen::MatrixXd Kernel::Cross(const Eigen::Ref<const Eigen::MatrixXd>& A,
                              const Eigen::Ref<const Eigen::MatrixXd>& B) const {
  Eigen::MatrixXd out(A.cols(), B.cols());
  CrossInto(A, B, out);
  return out;
}

void Kernel::CrossInto(const Eigen::Ref<const Eigen::MatrixXd>& A,
                       const Eigen::Ref<const Eigen::MatrixXd>& B,
                       Eigen::Ref<Eigen::MatrixXd> out) const {
  CheckInputs(A, "Cross");
  CheckInputs(B, "Cross");
  if (out.rows() != A.cols() || out.cols() != B.cols()) {
    throw std::invalid_argument("Kernel::CrossInto: output must be " + Size(A.cols(), B.cols()) +
                                ", got " + Size(out.rows(), out.cols()));
  }
  // Scaled A transposed (one contiguous column per input dimension), and r2 summed over the
  // dimensions in their order for every pair: each value depends on its pair alone, not on
  // how many columns A has or where they sit (Eigen's column-wise norms vectorise by layout),
  // so a point's kernel values, and the means made of them, are the same in any batch.
  // Every profile goes through ExpNonPositive, whose elements all take the same operations
  // (no partial-packet tail as in Eigen's exp, and 2.4 times its speed on AVX2, above). With
  // Eigen's exp the kernel row was 8% of the pool update at M = 20000, 7 outputs.
  // A is taken kCrossBlock columns at a time: the scaled block (9 KiB at d = 6), r2 and the
  // profile (1.5 KiB each) stay in L1, where whole-length arrays made several passes through
  // memory (the update's kernel row, 6 x 10000 x 1: 49 -> 39 us, bits unchanged).
  const Eigen::Index na = A.cols();
  const Eigen::Index block = std::min(na, kCrossBlock);
  Eigen::MatrixXd AsT(block, input_dim_);
  Eigen::ArrayXd r2(block), arg(block), prof(block);
  for (Eigen::Index i0 = 0; i0 < na; i0 += block) {
    const Eigen::Index w = std::min(block, na - i0);
    AsT.topRows(w) = A.middleCols(i0, w).transpose() * inv_lengthscales_.asDiagonal();
    for (Eigen::Index j = 0; j < B.cols(); ++j) {
      ScaledSquaredDistances(AsT.topRows(w), inv_lengthscales_, B.col(j), &r2);
      ProfileInto(type_, w, &r2, &arg, &prof);
      out.col(j).segment(i0, w) = signal_variance_ * prof.head(w).matrix();
    }
  }
}

Eigen::MatrixXd Kernel::Gram(const Eigen::Ref<const Eigen::MatrixXd>& X) const {
  CheckInputs(X, "Gram");
  // Lower triangle column by column, then mirrored: half the kernel evaluations of Cross.
  const Eigen::Index n = X.cols();
  const Eigen::MatrixXd Xs = inv_lengthscales_.asDiagonal() * X;
  Eigen::MatrixXd K(n, n);
  Eigen::ArrayXd r2;
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index tail = n - j;
    r2 = (Xs.rightCols(tail).colwise() - Xs.col(j)).colwise().squaredNorm().transpose().array();
    K.col(j).tail(tail) = signal_variance_ * Profile(type_, r2).matrix();
  }
  K.triangularView<Eigen::StrictlyUpper>() = K.transpose();
  K.diagonal().array() += noise_variance_;
  return K;
}

Eigen::MatrixXd Kernel::GramGradient(const Eigen::Ref<const Eigen::MatrixXd>& X, int p) const {
  CheckInputs(X, "GramGradient");
  if (p < 0 || p >= num_params()) {
    throw std::invalid_argument("Kernel::GramGradient: parameter index " + std::to_string(p) +
                                " outside [0, " + std::to_string(num_params()) + ")");
  }
  const Eigen::Index n = X.cols();
  if (p == noise_index()) {
    return 2.0 * noise_variance_ * Eigen::MatrixXd::Identity(n, n);
  }
  if (p == signal_index()) return 2.0 * Cross(X, X);
  const Eigen::MatrixXd Xs = inv_lengthscales_.asDiagonal() * X;
  Eigen::MatrixXd G(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::ArrayXXd D = (Xs.colwise() - Xs.col(j)).array().square();
    const Eigen::ArrayXd r2 = D.colwise().sum().transpose();
    const Eigen::ArrayXd dist = ard_ ? Eigen::ArrayXd(D.row(p).transpose()) : r2;
    G.col(j) = (signal_variance_ * LengthscaleFactor(type_, r2) * dist).matrix();
  }
  return G;
}

void Kernel::GramLowerInto(const Eigen::Ref<const Eigen::MatrixXd>& X, Eigen::MatrixXd* K) const {
  CheckInputs(X, "GramLowerInto");
  const Eigen::Index n = X.cols();
  if (K->rows() != n || K->cols() != n) K->setZero(n, n);
  // As CrossInto: scaled inputs one contiguous column per dimension, r2 summed over the
  // dimensions in order; the exponential by ExpNonPositive (vectorised, within 2 ulp).
  const Eigen::MatrixXd XsT = X.transpose() * inv_lengthscales_.asDiagonal();
  Eigen::ArrayXd r2(n), arg(n), prof(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index tail = n - j;
    ScaledSquaredDistances(XsT.bottomRows(tail), inv_lengthscales_, X.col(j), &r2);
    ProfileInto(type_, tail, &r2, &arg, &prof);
    K->col(j).tail(tail) = signal_variance_ * prof.head(tail).matrix();
    (*K)(j, j) += noise_variance_;
  }
}

Eigen::VectorXd Kernel::ContractGramGradients(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                              const Eigen::Ref<const Eigen::MatrixXd>& W,
                                              const Eigen::MatrixXd* gram) const {
  CheckInputs(X, "ContractGramGradients");
  const Eigen::Index n = X.cols();
  if (W.rows() != n || W.cols() != n) {
    throw std::invalid_argument("Kernel::ContractGramGradients: W must be " + Size(n, n) +
                                ", got " + Size(W.rows(), W.cols()));
  }
  if (gram != nullptr && (gram->rows() != n || gram->cols() != n)) {
    throw std::invalid_argument("Kernel::ContractGramGradients: gram must be " + Size(n, n) +
                                ", got " + Size(gram->rows(), gram->cols()));
  }
  // Only the squared exponential's factor follows from the profile alone.
  const bool reuse = gram != nullptr && type_ == KernelType::kSquaredExponential;
  const double inv_sf2 = 1.0 / signal_variance_;
  // W is symmetric: the strict lower triangle counts twice, the diagonal (r2 = 0, D = 0,
  // profile 1) adds W_jj to the signal term only. One pass over the pairs (i > j) for all
  // gradient components, on contiguous columns of the scaled inputs and buffers sized once.
  Eigen::VectorXd g = Eigen::VectorXd::Zero(num_params());
  const Eigen::MatrixXd XsT = X.transpose() * inv_lengthscales_.asDiagonal();
  Eigen::ArrayXd r2(n), profile(n), factor(n), weight(n), diff(n);
  Eigen::ArrayXd xs(input_dim_);
  double signal_sum = 0.0;
  for (Eigen::Index j = 0; j + 1 < n; ++j) {
    const Eigen::Index tail = n - j - 1;
    for (int k = 0; k < input_dim_; ++k) xs(k) = XsT(j, k);
    auto r = r2.head(tail);
    auto pr = profile.head(tail);
    auto fa = factor.head(tail);
    auto we = weight.head(tail);
    auto df = diff.head(tail);
    const auto w = W.col(j).tail(tail).array();
    if (!reuse || !ard_) {
      r.setZero();
      for (int k = 0; k < input_dim_; ++k) r += (XsT.col(k).tail(tail).array() - xs(k)).square();
    }
    if (reuse) {
      pr = gram->col(j).tail(tail).array() * inv_sf2;
      fa = pr;
    } else if (type_ == KernelType::kSquaredExponential) {
      pr = (-0.5 * r).exp();
      fa = pr;
    } else {
      df = (5.0 * r).sqrt();
      fa = (-df).exp();
      pr = (1.0 + df + df.square() * (1.0 / 3.0)) * fa;
      fa = (5.0 / 3.0) * (1.0 + df) * fa;
    }
    signal_sum += 2.0 * (w * pr).sum();
    we = 2.0 * w * fa;
    if (ard_) {
      for (int k = 0; k < input_dim_; ++k) {
        df = XsT.col(k).tail(tail).array() - xs(k);
        g(k) += (df.square() * we).sum();
      }
    } else {
      g(0) += (r * we).sum();
    }
  }
  signal_sum += W.trace();
  g.head(num_lengthscales()) *= signal_variance_;
  g(signal_index()) = 2.0 * signal_variance_ * signal_sum;
  g(noise_index()) = 2.0 * noise_variance_ * W.trace();
  return g;
}

}  // namespace twincal::calib
