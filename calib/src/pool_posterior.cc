// SPDX-License-Identifier: MIT
#include "twincal/calib/pool_posterior.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "twincal/calib/dense_cholesky.h"

namespace twincal::calib {
namespace {

constexpr Eigen::Index kRebuildBlock = 512;  // candidates per triangular solve
// Most candidates per accumulator chunk (96 KiB of doubles, in L2). A range is cut into equal
// chunks: a short chunk restarts the strided row streams of V too often. M = 20000 on 2
// threads used to stream as 8192 + 1808 per thread; a microbenchmark of this loop streamed
// 2048-wide chunks at 33 GB/s and 8192-wide ones at 56 GB/s (docs/performance.md).
constexpr Eigen::Index kUpdateChunk = 12288;

// Runs body(c0, w) over [begin, end) cut into the fewest chunks of at most kUpdateChunk
// candidates, of equal width up to one.
template <typename Body>
void ForEachChunk(Eigen::Index begin, Eigen::Index end, Body body) {
  const Eigen::Index total = end - begin;
  if (total <= 0) return;
  const Eigen::Index chunks = (total + kUpdateChunk - 1) / kUpdateChunk;
  for (Eigen::Index k = 0; k < chunks; ++k) {
    const Eigen::Index c0 = begin + total * k / chunks, c1 = begin + total * (k + 1) / chunks;
    body(c0, c1 - c0);
  }
}

// Runs body(begin, end) over [0, m) split in `threads` contiguous ranges.
template <typename Body>
void ParallelRanges(Eigen::Index m, int threads, Body body) {
  threads = static_cast<int>(std::max<Eigen::Index>(1, std::min<Eigen::Index>(threads, m)));
  if (threads <= 1) {
    body(Eigen::Index{0}, m);
    return;
  }
  std::vector<std::thread> pool;
  const Eigen::Index step = (m + threads - 1) / threads;
  for (int t = 1; t < threads; ++t) {
    const Eigen::Index b = std::min(m, t * step), e = std::min(m, (t + 1) * step);
    pool.emplace_back([=] { body(b, e); });
  }
  body(Eigen::Index{0}, std::min(m, step));
  for (auto& t : pool) t.join();
}

// acc(0:w) -= V(0:n, c0:c0+w)^T l for V row-major with row stride m (the column capacity): one
// streaming pass over the n row segments, four rows at a time so that each accumulator element is
// loaded and stored once per four rows. T is the storage type; the sums run in T (float32 storage
// multiplies in float, its own precision). The loop is written for the compiler to
// vectorise over j; target_clones adds an AVX2 build picked at load time on CPUs that have
// it. Both builds perform the same IEEE operations in the same order (no FMA contraction,
// no reassociation), so the result does not depend on the CPU.
template <typename T>
inline void SubtractRowsImpl(const T* V, Eigen::Index m, const T* l, Eigen::Index n,
                             Eigen::Index c0, Eigen::Index w, T* __restrict acc) {
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4) {
    const T* r0 = V + i * m + c0;
    const T* r1 = r0 + m;
    const T* r2 = r1 + m;
    const T* r3 = r2 + m;
    const T a0 = l[i], a1 = l[i + 1], a2 = l[i + 2], a3 = l[i + 3];
    for (Eigen::Index j = 0; j < w; ++j) {
      acc[j] -= ((a0 * r0[j] + a1 * r1[j]) + (a2 * r2[j] + a3 * r3[j]));
    }
  }
  for (; i < n; ++i) {
    const T* r = V + i * m + c0;
    const T a = l[i];
    for (Eigen::Index j = 0; j < w; ++j) acc[j] -= a * r[j];
  }
}

__attribute__((target_clones("avx2", "default"))) void SubtractRows(const double* V, Eigen::Index m,
                                                                    const double* l, Eigen::Index n,
                                                                    Eigen::Index c0, Eigen::Index w,
                                                                    double* __restrict acc) {
  SubtractRowsImpl(V, m, l, n, c0, w, acc);
}

__attribute__((target_clones("avx2", "default"))) void SubtractRows(const float* V, Eigen::Index m,
                                                                    const float* l, Eigen::Index n,
                                                                    Eigen::Index c0, Eigen::Index w,
                                                                    float* __restrict acc) {
  SubtractRowsImpl(V, m, l, n, c0, w, acc);
}

// Replaces *buffer by one of `count` elements holding its first `rows` rows: `cols` values
// of each, from row stride `old_stride` to `new_stride`. LargeBuffer leaves the rest of the
// memory untouched, so the resident set grows only as rows are written.
template <typename T>
void Regrow(LargeBuffer<T>* buffer, std::size_t count, Eigen::Index rows, Eigen::Index old_stride,
            Eigen::Index new_stride, Eigen::Index cols) {
  LargeBuffer<T> fresh(count);
  if (*buffer && cols > 0) {
    if (old_stride == new_stride && cols == old_stride) {
      std::memcpy(fresh.get(), buffer->get(), static_cast<std::size_t>(rows * cols) * sizeof(T));
    } else {
      for (Eigen::Index i = 0; i < rows; ++i) {
        std::memcpy(fresh.get() + i * new_stride, buffer->get() + i * old_stride,
                    static_cast<std::size_t>(cols) * sizeof(T));
      }
    }
  }
  *buffer = std::move(fresh);
}

}  // namespace

PoolPosterior::PoolPosterior(const Eigen::Ref<const Eigen::MatrixXd>& candidates,
                             PoolPosteriorOptions options)
    : candidates_(candidates), options_(options) {
  if (candidates_.cols() < 1 || candidates_.rows() < 1) {
    throw std::invalid_argument("PoolPosterior: candidates must be d x M with d, M >= 1, got " +
                                std::to_string(candidates_.rows()) + " x " +
                                std::to_string(candidates_.cols()));
  }
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("PoolPosterior: " + why);
  stride_ = std::max<Eigen::Index>(candidates_.cols(), options_.column_capacity);
}

std::size_t PoolPosterior::storage_bytes() const {
  std::size_t bytes = 0;
  const std::size_t elem = BytesPerEntry(options_.storage);
  for (const auto& g : groups_) bytes += static_cast<std::size_t>(g.capacity) * stride_ * elem;
  return bytes;
}

void PoolPosterior::Reserve(Eigen::Index rows) {
  const Eigen::Index m = stride_;
  for (auto& g : groups_) {
    if (rows <= g.capacity) continue;
    Eigen::Index cap = std::max<Eigen::Index>(rows, options_.capacity);
    if (g.capacity > 0) cap = std::max(cap, g.capacity + g.capacity / 2 + 16);
    const std::size_t count = static_cast<std::size_t>(cap) * m;
    const Eigen::Index rows_kept = std::min(n_, g.capacity);
    if (options_.storage == PoolStorage::kFloat32) {
      Regrow(&g.v32, count, rows_kept, m, m, m);
    } else {
      Regrow(&g.v64, count, rows_kept, m, m, m);
    }
    g.capacity = cap;
  }
}

void PoolPosterior::ReserveColumns(Eigen::Index cols) {
  if (cols <= stride_) return;
  const Eigen::Index stride = std::max(cols, stride_ + stride_ / 2 + 64);
  const Eigen::Index m = candidates_.cols();  // valid columns to keep per row
  for (auto& g : groups_) {
    if (g.capacity == 0) continue;
    const std::size_t count = static_cast<std::size_t>(g.capacity) * stride;
    const Eigen::Index rows = std::min(n_, g.capacity);
    const Eigen::Index keep = std::min(m, stride_);
    if (options_.storage == PoolStorage::kFloat32) {
      Regrow(&g.v32, count, rows, stride_, stride, keep);
    } else {
      Regrow(&g.v64, count, rows, stride_, stride, keep);
    }
  }
  stride_ = stride;
}

bool PoolPosterior::CurrentWith(const MultiOutputGp& gp) const {
  if (!built_ || gp.size() != n_ || static_cast<int>(groups_.size()) != gp.num_groups())
    return false;
  for (int g = 0; g < gp.num_groups(); ++g) {
    if (groups_[g].factor_version != gp.group(g).factor_version() ||
        groups_[g].data_version != gp.group(g).data_version())
      return false;
  }
  return true;
}

void PoolPosterior::CheckGp(const MultiOutputGp& gp) const {
  if (gp.input_dim() != candidates_.rows()) {
    throw std::invalid_argument("PoolPosterior: GP input_dim " + std::to_string(gp.input_dim()) +
                                " differs from the candidates' dimension " +
                                std::to_string(candidates_.rows()));
  }
}

void PoolPosterior::FillColumns(const MultiOutputGp& gp, Eigen::Index first, Eigen::Index last,
                                const std::vector<bool>& which) {
  const Eigen::Index m = stride_;
  const Eigen::Index n = n_;
  const OutputNormalizer& norm = gp.normalizer();
  const bool f32 = options_.storage == PoolStorage::kFloat32;

  ParallelRanges(last - first, options_.num_threads, [&](Eigen::Index b0, Eigen::Index e0) {
    const Eigen::Index begin = first + b0, end = first + e0;
    // The block of candidates j0 .. j0 + b as b x n: K(X*, X), then V^T = K(X*, X) L^-T, so
    // that column i is row i of V over the block (contiguous on both sides of the copy).
    Eigen::MatrixXd Vt;
    Eigen::VectorXd var;
    for (int g = 0; g < gp.num_groups(); ++g) {
      if (!which.empty() && !which[g]) continue;
      const GaussianProcess& gpg = gp.group(g);
      const Eigen::Ref<const Eigen::MatrixXd> L = gpg.cholesky().topLeftCorner(n, n);
      const Eigen::MatrixXd beta = gpg.beta().topRows(n);
      const double sf2 = gpg.kernel().signal_variance();
      Group& grp = groups_[g];
      for (Eigen::Index j0 = begin; j0 < end; j0 += kRebuildBlock) {
        const Eigen::Index b = std::min(kRebuildBlock, end - j0);
        Vt.resize(b, n);
        var.setConstant(b, sf2);
        if (n > 0) {
          gpg.kernel().CrossInto(candidates_.middleCols(j0, b), gpg.inputs().leftCols(n), Vt);
          SolveTransposedLowerFromRightInPlace(L, Vt);
        }
        for (Eigen::Index i = 0; i < n; ++i) {
          const auto col = Vt.col(i);
          var -= col.cwiseAbs2();
          if (f32) {
            Eigen::Map<Eigen::VectorXf>(grp.v32.get() + i * m + j0, b) = col.cast<float>();
          } else {
            Eigen::Map<Eigen::VectorXd>(grp.v64.get() + i * m + j0, b) = col;
          }
        }
        for (int c = 0; c < beta.cols(); ++c) {
          const int o = gp.shared_kernel() ? c : g;
          const double s = norm.scale(o);
          if (n > 0) {
            mean_.col(o).segment(j0, b) = ((Vt * beta.col(c)).array() * s + norm.mean(o)).matrix();
          } else {
            mean_.col(o).segment(j0, b).setConstant(norm.mean(o));
          }
          variance_.col(o).segment(j0, b) = var * (s * s);
        }
      }
    }
  });
}

PoolUpdateReport PoolPosterior::Rebuild(const MultiOutputGp& gp) {
  CheckGp(gp);
  PoolUpdateReport report;
  report.rebuilt = true;
  for (int g = 0; g < gp.num_groups(); ++g) {
    if (!gp.group(g).ok()) {
      report.ok = false;
      report.message = "group " + std::to_string(g) + " has no valid factor";
      built_ = false;
      return report;
    }
  }
  const Eigen::Index m = candidates_.cols();
  const Eigen::Index n = gp.size();
  if (static_cast<int>(groups_.size()) != gp.num_groups()) {
    groups_.clear();
    groups_.resize(gp.num_groups());
  }
  n_ = 0;  // nothing worth keeping when growing
  ReserveColumns(m);
  Reserve(std::max<Eigen::Index>(n, 1));
  n_ = n;
  mean_.resize(m, gp.num_outputs());
  variance_.resize(m, gp.num_outputs());
  FillColumns(gp, 0, m);
  RecordVersions(gp);
  built_ = true;
  return report;
}

void PoolPosterior::RecordVersions(const MultiOutputGp& gp) {
  for (int g = 0; g < gp.num_groups(); ++g) {
    groups_[g].factor_version = gp.group(g).factor_version();
    groups_[g].data_version = gp.group(g).data_version();
  }
}

void PoolPosterior::RefreshFromV(const MultiOutputGp& gp, int g) {
  const GaussianProcess& gpg = gp.group(g);
  const Eigen::Index n = n_;
  const Eigen::MatrixXd beta = gpg.beta().topRows(n);
  const double sf2 = gpg.kernel().signal_variance();
  const OutputNormalizer& norm = gp.normalizer();
  const bool f32 = options_.storage == PoolStorage::kFloat32;
  const Group& grp = groups_[g];
  ParallelRanges(candidates_.cols(), options_.num_threads, [&](Eigen::Index begin, Eigen::Index end) {
    Eigen::VectorXd v;
    ForEachChunk(begin, end, [&](Eigen::Index c0, Eigen::Index w) {
      Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(w, beta.cols());
      Eigen::VectorXd var = Eigen::VectorXd::Constant(w, sf2);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (f32) {
          v = Eigen::Map<const Eigen::VectorXf>(grp.v32.get() + i * stride_ + c0, w).cast<double>();
        } else {
          v = Eigen::Map<const Eigen::VectorXd>(grp.v64.get() + i * stride_ + c0, w);
        }
        for (Eigen::Index c = 0; c < beta.cols(); ++c) mean.col(c) += beta(i, c) * v;
        var -= v.cwiseAbs2();
      }
      for (Eigen::Index c = 0; c < beta.cols(); ++c) {
        const int o = gp.shared_kernel() ? static_cast<int>(c) : g;
        const double s = norm.scale(o);
        mean_.col(o).segment(c0, w) = (mean.col(c).array() * s + norm.mean(o)).matrix();
        variance_.col(o).segment(c0, w) = var * (s * s);
      }
    });
  });
}

PoolUpdateReport PoolPosterior::Update(const MultiOutputGp& gp) {
  CheckGp(gp);
  const Eigen::Index n = n_;
  const bool same_groups = built_ && static_cast<int>(groups_.size()) == gp.num_groups();
  if (!same_groups || gp.size() < n || gp.size() > n + 1 || n == 0) return Rebuild(gp);
  // At most one new observation: rebuild the groups with a new factor, recompute the mean
  // and variance of those with new targets from their V, then append the new row.
  PoolUpdateReport report;
  std::vector<bool> stale(gp.num_groups());
  bool any_stale = false;
  for (int g = 0; g < gp.num_groups(); ++g) {
    if (!gp.group(g).ok()) return Rebuild(gp);  // reports the invalid group
    stale[g] = groups_[g].factor_version != gp.group(g).factor_version();
    any_stale = any_stale || stale[g];
  }
  if (any_stale) {
    FillColumns(gp, 0, candidates_.cols(), stale);
    report.rebuilt = true;
  }
  for (int g = 0; g < gp.num_groups(); ++g) {
    if (!stale[g] && groups_[g].data_version != gp.group(g).data_version()) RefreshFromV(gp, g);
  }
  RecordVersions(gp);
  if (gp.size() == n + 1) AppendRow(gp);
  return report;
}

void PoolPosterior::AppendRow(const MultiOutputGp& gp) {
  const Eigen::Index n = n_;
  const Eigen::Index m = candidates_.cols();
  Reserve(n + 1);
  const OutputNormalizer& norm = gp.normalizer();
  const bool f32 = options_.storage == PoolStorage::kFloat32;

  // Per group: the new Cholesky row and beta row, copied once.
  struct NewRow {
    Eigen::VectorXd l;
    Eigen::VectorXf lf;
    double lnn;
    Eigen::VectorXd b;
    Eigen::VectorXd x;
  };
  std::vector<NewRow> rows(gp.num_groups());
  for (int g = 0; g < gp.num_groups(); ++g) {
    const GaussianProcess& gpg = gp.group(g);
    const auto L = gpg.cholesky();
    rows[g].l = L.row(n).head(n).transpose();
    rows[g].lf = rows[g].l.cast<float>();
    rows[g].lnn = L(n, n);
    rows[g].b = gpg.beta().row(n).transpose();
    rows[g].x = gpg.inputs().col(n);
  }

  ParallelRanges(m, options_.num_threads, [&](Eigen::Index begin, Eigen::Index end) {
    Eigen::VectorXd acc(kUpdateChunk);
    Eigen::VectorXf acc32(kUpdateChunk);
    for (int g = 0; g < gp.num_groups(); ++g) {
      const GaussianProcess& gpg = gp.group(g);
      const NewRow& r = rows[g];
      Group& grp = groups_[g];
      ForEachChunk(begin, end, [&](Eigen::Index c0, Eigen::Index w) {
        auto a = acc.head(w);
        gpg.kernel().CrossInto(candidates_.middleCols(c0, w), r.x, a);
        if (f32) {
          auto a32 = acc32.head(w);
          a32.setZero();  // the float sum alone; the kernel value stays in double
          SubtractRows(grp.v32.get(), stride_, r.lf.data(), n, c0, w, a32.data());
          a += a32.cast<double>();
        } else {
          SubtractRows(grp.v64.get(), stride_, r.l.data(), n, c0, w, a.data());
        }
        a /= r.lnn;
        if (f32) {
          float* row = grp.v32.get() + n * stride_ + c0;
          for (Eigen::Index j = 0; j < w; ++j) row[j] = static_cast<float>(a(j));
        } else {
          double* row = grp.v64.get() + n * stride_ + c0;
          for (Eigen::Index j = 0; j < w; ++j) row[j] = a(j);
        }
        for (int c = 0; c < r.b.size(); ++c) {
          const int o = gp.shared_kernel() ? c : g;
          const double s = norm.scale(o);
          mean_.col(o).segment(c0, w) += (s * r.b(c)) * a;
          variance_.col(o).segment(c0, w).array() -= (s * s) * a.array().square();
        }
      });
    }
  });
  n_ = n + 1;
}

PoolUpdateReport PoolPosterior::AddCandidates(const Eigen::Ref<const Eigen::MatrixXd>& q_new,
                                              const MultiOutputGp& gp) {
  CheckGp(gp);
  if (q_new.rows() != candidates_.rows()) {
    throw std::invalid_argument("PoolPosterior::AddCandidates: candidates of dimension " +
                                std::to_string(q_new.rows()) + ", the pool's is " +
                                std::to_string(candidates_.rows()));
  }
  if (q_new.cols() == 0) return {};
  const bool current = CurrentWith(gp);
  const Eigen::Index m0 = candidates_.cols(), m1 = m0 + q_new.cols();
  ReserveColumns(m1);
  candidates_.conservativeResize(Eigen::NoChange, m1);
  candidates_.rightCols(q_new.cols()) = q_new;
  if (!built_) return {};
  if (!current) return Rebuild(gp);
  mean_.conservativeResize(m1, Eigen::NoChange);
  variance_.conservativeResize(m1, Eigen::NoChange);
  FillColumns(gp, m0, m1);
  return {};
}

Eigen::VectorXd PoolPosterior::VRow(int g, int i) const {
  if (g < 0 || g >= static_cast<int>(groups_.size()) || i < 0 || i >= n_) {
    throw std::invalid_argument("PoolPosterior::VRow: group " + std::to_string(g) + " row " +
                                std::to_string(i) + " outside " + std::to_string(groups_.size()) +
                                " x " + std::to_string(n_));
  }
  const Eigen::Index m = candidates_.cols();
  Eigen::VectorXd out(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    out(j) = options_.storage == PoolStorage::kFloat32
                 ? static_cast<double>(groups_[g].v32[i * stride_ + j])
                 : groups_[g].v64[i * stride_ + j];
  }
  return out;
}

}  // namespace twincal::calib
