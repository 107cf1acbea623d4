// Tests for core/options: YAML into typed structs, unknown keys, wrong types, overrides.
#include "core/options.h"

#include <gtest/gtest.h>

#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

struct Inner {
  int n = 3;
  std::string mode = "a";
  template <class V>
  void Visit(V& v) {
    v("n", n);
    v("mode", mode);
  }
  void Validate() const { RequireOneOf(mode, {"a", "b"}, "inner.mode"); }
};

struct Outer {
  double x = 1.5;
  bool flag = false;
  std::vector<double> list = {1, 2};
  Inner inner;
  template <class V>
  void Visit(V& v) {
    v("x", x);
    v("flag", flag);
    v("list", list);
    v("inner", inner);
  }
  void Validate() const { inner.Validate(); }
};

Outer Load(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  test::TempDir dir;
  WriteTextFileAtomic(dir / "c.yaml", yaml);
  return LoadOptionsFile<Outer>(dir / "c.yaml", overrides);
}

std::string ErrorOf(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  try {
    Load(yaml, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OptionsTest, AbsentKeysKeepDefaults) {
  const Outer o = Load("x: 2.5\ninner:\n  n: 7\n");
  EXPECT_DOUBLE_EQ(o.x, 2.5);
  EXPECT_EQ(o.inner.n, 7);
  EXPECT_EQ(o.inner.mode, "a");
  EXPECT_EQ(o.list, (std::vector<double>{1, 2}));
}

TEST(OptionsTest, UnknownKeyNamesFileKeyAndLine) {
  const std::string e = ErrorOf("x: 1\ninner:\n  n: 2\n  colour: red\n");
  EXPECT_NE(e.find("c.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key inner.colour (line 4)"), std::string::npos) << e;
  EXPECT_NE(e.find("mode"), std::string::npos) << "the message lists the known keys: " << e;
}

TEST(OptionsTest, WrongTypeNamesKeyAndExpectation) {
  const std::string e = ErrorOf("inner:\n  n: three\n");
  EXPECT_NE(e.find("c.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("inner.n: expected an integer, got 'three'"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("inner: 5\n").find("expected a mapping"), std::string::npos);
}

TEST(OptionsTest, ValidateRunsAfterReading) {
  EXPECT_NE(ErrorOf("inner: {mode: c}\n").find("inner.mode: expected a|b, got 'c'"), std::string::npos);
}

TEST(OptionsTest, OverridesApplyBeforeReadingAndUnknownOnesFail) {
  const Outer o = Load("x: 1\n", {"inner.n=9", "x=4", "flag=true", "list=[3, 4, 5]"});
  EXPECT_EQ(o.inner.n, 9);
  EXPECT_DOUBLE_EQ(o.x, 4);
  EXPECT_TRUE(o.flag);
  EXPECT_EQ(o.list, (std::vector<double>{3, 4, 5}));
  EXPECT_NE(ErrorOf("x: 1\n", {"inner.nn=1"}).find("unknown key inner.nn"), std::string::npos);
  EXPECT_NE(ErrorOf("x: 1\n", {"novalue"}).find("expected section.key=value"), std::string::npos);
  EXPECT_NE(ErrorOf("x: 1\n", {"x.y=1"}).find("'x' is not a section"), std::string::npos);
}

TEST(OptionsTest, PrintableFormRoundTrips) {
  Outer o;
  o.x = 0.25;
  o.inner.mode = "b";
  const std::string text = OptionsToString(o);
  test::TempDir dir;
  WriteTextFileAtomic(dir / "r.yaml", text);
  const Outer back = LoadOptionsFile<Outer>(dir / "r.yaml");
  EXPECT_DOUBLE_EQ(back.x, 0.25);
  EXPECT_EQ(back.inner.mode, "b");
  EXPECT_EQ(OptionsToString(back), text);
}

// yaml-cpp keeps both entries of a repeated key and reads the first: 64 was used silently.
TEST(OptionsTest, DuplicateKeysAreErrorsNamingBothLines) {
  std::string e = ErrorOf("x: 1\ninner:\n  n: 64\n  mode: a\n  n: 32\n");
  EXPECT_NE(e.find("c.yaml:5: duplicate key 'n' (first at line 3)"), std::string::npos) << e;
  e = ErrorOf("x: 1\nflag: true\nx: 2\n");
  EXPECT_NE(e.find("c.yaml:3: duplicate key 'x' (first at line 1)"), std::string::npos) << e;
  // The same key in two different mappings is not a duplicate.
  EXPECT_NO_THROW(LoadYamlText("a: {n: 1}\nb: {n: 2}\n", "t"));
}

// Nine levels of aliases doubling make 2^9 x 10^... nodes from a few lines: refused, bounded.
TEST(OptionsTest, AliasBombsAreRefusedNotExpanded) {
  std::string bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n";
  std::string prev = "a";
  for (char c = 'b'; c <= 'j'; ++c) {
    const std::string me(1, c);
    bomb += me + ": &" + me + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *" : "*") + prev;
    bomb += "]\n";
    prev = me;
  }
  test::ExpectThrowNaming<ConfigError>([&] { LoadYamlText(bomb, "bomb.yaml"); }, {"bomb.yaml", "YAML nodes"});
}

// A bad --set value was blamed on "c.yaml:1" (the value has no line in the file).
TEST(OptionsTest, ABadSetValueIsBlamedOnTheSet) {
  std::string e = ErrorOf("x: 1\n", {"inner.n=abc"});
  EXPECT_NE(e.find("--set 'inner.n=abc': inner.n: expected an integer, got 'abc'"), std::string::npos) << e;
  EXPECT_EQ(e.find("c.yaml:1"), std::string::npos) << e;
  e = ErrorOf("x: 1\n", {"inner.typo=3"});
  EXPECT_NE(e.find("--set 'inner.typo=3': unknown key inner.typo"), std::string::npos) << e;
  // The file's own mistakes keep their file and line.
  e = ErrorOf("x: 1\ninner:\n  n: xyz\n", {"x=2"});
  EXPECT_NE(e.find("c.yaml:3: inner.n: expected an integer"), std::string::npos) << e;
}

TEST(OptionsTest, AnEmptySetValueIsAnErrorNotTheDefault) {
  const std::string e = ErrorOf("x: 1\n", {"inner.n="});
  EXPECT_NE(e.find("--set 'inner.n=': empty value"), std::string::npos) << e;
  // An empty string, said so, reaches the option (and its validation).
  EXPECT_NE(ErrorOf("x: 1\n", {"inner.mode=''"}).find("inner.mode: expected a|b, got ''"), std::string::npos);
}

// Found by tests/fuzz/config_fuzzer (regressions/config_fuzzer/scalar_top_level_with_set.yaml):
// a file whose top level is a scalar made --set die of yaml-cpp's BadSubscript.
TEST(OptionsTest, SetOnAFileThatIsNotAMappingIsAConfigError) {
  EXPECT_NE(ErrorOf("just a scalar\n", {"x=2"}).find("--set 'x=2': the config file's top level is not a mapping"),
            std::string::npos);
  EXPECT_NE(ErrorOf("- a\n- b\n", {"x=2"}).find("not a mapping"), std::string::npos);
}

// Found by tests/fuzz/config_fuzzer (regressions/config_fuzzer/complex_key.yaml): a complex
// key made CheckNoUnknownKeys die of yaml-cpp's BadConversion.
TEST(OptionsTest, AComplexKeyIsAConfigErrorNamingTheLine) {
  std::string e = ErrorOf("x: 1\n? [a, b]\n: 3\n");
  EXPECT_NE(e.find("c.yaml:2: top level: a key that is not a plain name"), std::string::npos) << e;
  e = ErrorOf("inner:\n  ? {k: v}\n  : 3\n");
  EXPECT_NE(e.find("c.yaml:2: inner: a key that is not a plain name"), std::string::npos) << e;
}

TEST(OptionsTest, SyntaxErrorNamesLine) {
  const std::string e = ErrorOf("x: 1\ninner: [1, 2\n");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
}

}  // namespace
}  // namespace skyear
