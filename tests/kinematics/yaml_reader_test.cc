// SPDX-License-Identifier: MIT
// The one YAML reader: problems collected and thrown together in file order, near-miss
// suggestions, duplicate keys, required fields, number limits, file errors, warnings.
#include "twincal/kinematics/yaml_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace twincal::kinematics {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

struct Section {
  double mass = 1.0;
  int steps = 5;
  bool on = false;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

std::vector<Field> Fields(Section* s) {
  return {Required(NumberField("mass", &s->mass, "a mass in kg", kNonNegative), "kg"),
          IntegerField("steps", &s->steps, "an integer >= 1", 1), BoolField("on", &s->on),
          Vector3Field("p", &s->p, "a position in m")};
}

// The problems of reading `text` as one Section, or none.
std::vector<std::string> Problems(const std::string& text, NumberLimits limits = {}) {
  YamlReader r("f.yaml", limits);
  Section s;
  try {
    r.BindFields(r.Parse(text), "", Fields(&s));
    r.ThrowIfErrors();
  } catch (const YamlErrors& e) {
    return e.problems();
  }
  return {};
}

TEST(YamlReaderTest, BindsATable) {
  YamlReader r("f.yaml");
  Section s;
  r.BindFields(r.Parse("mass: 2.5\nsteps: 7\non: true\np: [1, 2, 3]\n"), "", Fields(&s));
  r.ThrowIfErrors();
  EXPECT_EQ(s.mass, 2.5);
  EXPECT_EQ(s.steps, 7);
  EXPECT_TRUE(s.on);
  EXPECT_EQ(s.p, Eigen::Vector3d(1, 2, 3));
}

TEST(YamlReaderTest, CollectsEveryProblemInFileOrder) {
  EXPECT_THAT(Problems("stepz: 0\nmass: -1\non: maybe\np: [1, 2]\n"),
              ElementsAre("f.yaml:1: stepz: unknown key 'stepz' (did you mean 'steps'?)",
                          "f.yaml:2: mass: expected a mass in kg, got \"-1\"",
                          "f.yaml:3: on: expected true or false, got \"maybe\"",
                          "f.yaml:4: p: expected 3 values, got 2"));
}

TEST(YamlReaderTest, RequiredFieldAndNonMapping) {
  EXPECT_THAT(Problems("steps: 2\n"),
              ElementsAre("f.yaml:1: mass: missing required field (kg)"));
  EXPECT_THAT(Problems("[1, 2]\n"), ElementsAre("f.yaml:1: expected a mapping, got a list"));
}

TEST(YamlReaderTest, ThrowsAtOnceOnSyntaxAndDuplicateKeys) {
  EXPECT_THAT(Problems("mass: [1,\n"), ElementsAre(HasSubstr("malformed YAML")));
  EXPECT_THAT(Problems("mass: 1\nsteps: 2\nmass: 3\n"),
              ElementsAre("f.yaml:3: mass: duplicate key (first given at line 1); give each "
                          "key once"));
  EXPECT_THAT(Problems("? [a]\n: 1\n"),
              ElementsAre(HasSubstr("f.yaml:1: expected a plain key (a name), got a list"),
                          HasSubstr("missing required field")));
}

TEST(YamlReaderTest, NumberLimits) {
  EXPECT_THAT(Problems("mass: 2e9\n"),
              ElementsAre("f.yaml:1: mass: expected a mass in kg of magnitude at most 1e9, got "
                          "\"2e9\""));
  EXPECT_THAT(Problems("mass: .inf\n"), ElementsAre(HasSubstr("expected a mass in kg")));
  // The twin's limits: 1e15, non-finite values left to IsValid.
  EXPECT_TRUE(Problems("mass: 2e9\n", {15, false}).empty());
  EXPECT_TRUE(Problems("mass: .inf\n", {15, false}).empty());
}

TEST(YamlReaderTest, FileErrorsNameTheFile) {
  try {
    YamlReader("/nonexistent/x.yaml").ParseFile();
    ADD_FAILURE() << "no error";
  } catch (const ModelError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/x.yaml: cannot open the file");
    EXPECT_EQ(e.source(), "/nonexistent/x.yaml");
  }
}

TEST(YamlReaderTest, FirstProblemIsTheModelErrorParts) {
  try {
    YamlReader r("f.yaml");
    r.Error(4, "a.b", "second");
    r.Error(2, "c", "first");
    r.ThrowIfErrors();
    ADD_FAILURE() << "no error";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.element(), "c");
    EXPECT_STREQ(e.what(), "f.yaml:2: c: first\nf.yaml:4: a.b: second");
  }
}

TEST(YamlReaderTest, WarningsAreKeptAndDoNotThrow) {
  YamlReader r("f.yaml");
  const YAML::Node root = r.Parse("old: 1\n");
  r.Warning(root["old"], "old", "deprecated; use 'new'");
  EXPECT_NO_THROW(r.ThrowIfErrors());
  EXPECT_THAT(r.warnings(), ElementsAre("f.yaml:1: old: warning: deprecated; use 'new'"));
}

TEST(YamlReaderTest, NearestNeedsACloseWord) {
  EXPECT_EQ(YamlReader::Nearest("budjet", {"budget", "seed"}), "budget");
  EXPECT_EQ(YamlReader::Nearest("colour", {"type", "kind"}), "");
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
}

}  // namespace
}  // namespace twincal::kinematics
