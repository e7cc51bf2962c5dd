// A small test harness for plain CTest executables (they must build with -DDC3DCD_BUILD_UI=OFF,
// where QtTest is absent). Each TEST_CASE runs in order; a failed CHECK records and continues, a
// failed REQUIRE ends that case. main() prints "N passed, N failed" and returns non-zero on failure.
// `./test_x NAME` runs only the cases whose name contains NAME; `--case "NAME"` only the case named
// exactly NAME; `--list` prints the case names, one a line (CTest registers one entry per case).
#pragma once

#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace dc3dcd::test {

struct Case {
  const char* name;
  std::function<void()> body;
};
std::vector<Case>& registry();
struct Registrar {
  Registrar(const char* name, std::function<void()> body) { registry().push_back({name, std::move(body)}); }
};
struct RequireFailed {};
// SKIP(why): the case cannot run here (its data or tool is absent). The executable then exits 77,
// CTest's skip status (SKIP_RETURN_CODE), unless a case failed; under CI=true a skip is a failure,
// so a CI machine that lost its data never passes vacuously.
struct SkipCase {
  std::string why;
};
[[noreturn]] void skipCase(const std::string& why);
void recordFailure(const char* file, int line, const std::string& what);

// The shared/ folder beside the clone (env DC3DCD_SHARED_DIR overrides the configured path).
std::string sharedDir();
// The source tree and the build folder (env DC3DCD_SOURCE_DIR / DC3DCD_BINARY_DIR, set by CTest;
// else found from this executable's build folder). Not compiled in: ccache then hits across clones.
std::string sourceDir();
std::string binaryDir();
// A fresh, empty temporary directory for this test process (removed at exit).
std::string tempDir();

template <class A, class B>
std::string describeEq(const char* ea, const char* eb, const A& a, const B& b) {
  std::ostringstream s;
  s.precision(17);
  s << ea << " == " << eb << "  (" << a << " vs " << b << ")";
  return s.str();
}

}  // namespace dc3dcd::test

#define DC3DCD_CAT2(a, b) a##b
#define DC3DCD_CAT(a, b) DC3DCD_CAT2(a, b)
#define TEST_CASE(name)                                                                  \
  static void DC3DCD_CAT(test_fn_, __LINE__)();                                          \
  static ::dc3dcd::test::Registrar DC3DCD_CAT(test_reg_, __LINE__)(name, DC3DCD_CAT(test_fn_, __LINE__)); \
  static void DC3DCD_CAT(test_fn_, __LINE__)()

#define SKIP(why) ::dc3dcd::test::skipCase(why)

#define CHECK(cond)                                                      \
  do {                                                                   \
    if (!(cond)) ::dc3dcd::test::recordFailure(__FILE__, __LINE__, #cond); \
  } while (0)
#define REQUIRE(cond)                                                    \
  do {                                                                   \
    if (!(cond)) {                                                       \
      ::dc3dcd::test::recordFailure(__FILE__, __LINE__, #cond);          \
      throw ::dc3dcd::test::RequireFailed{};                             \
    }                                                                    \
  } while (0)
#define CHECK_EQ(a, b)                                                                     \
  do {                                                                                     \
    const auto va_ = (a);                                                                  \
    const auto vb_ = (b);                                                                  \
    if (!(va_ == vb_))                                                                     \
      ::dc3dcd::test::recordFailure(__FILE__, __LINE__, ::dc3dcd::test::describeEq(#a, #b, va_, vb_)); \
  } while (0)
#define CHECK_NEAR(a, b, tol)                                                              \
  do {                                                                                     \
    const double va_ = double(a), vb_ = double(b);                                         \
    if (!(std::fabs(va_ - vb_) <= double(tol)))                                            \
      ::dc3dcd::test::recordFailure(__FILE__, __LINE__,                                    \
          ::dc3dcd::test::describeEq(#a, #b, va_, vb_) + " tol " + std::to_string(double(tol))); \
  } while (0)
// Checks that `expr` throws a std::exception whose what() contains `substring`.
#define CHECK_THROWS_WITH(expr, substring)                                                 \
  do {                                                                                     \
    bool thrown_ = false;                                                                  \
    try {                                                                                  \
      expr;                                                                                \
    } catch (const std::exception& e_) {                                                   \
      thrown_ = true;                                                                      \
      if (std::string(e_.what()).find(substring) == std::string::npos)                     \
        ::dc3dcd::test::recordFailure(__FILE__, __LINE__,                                  \
            std::string(#expr " threw \"") + e_.what() + "\", expected \"" + (substring) + "\""); \
    }                                                                                      \
    if (!thrown_) ::dc3dcd::test::recordFailure(__FILE__, __LINE__, #expr " did not throw"); \
  } while (0)
