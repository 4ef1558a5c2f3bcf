#include <atomic>
#include <catch2/catch.hpp>
#include <sstream>

#include "util/constants.h"
#include "util/diagnostics.h"
#include "util/hash.h"
#include "util/parallel.h"

using namespace reyes;

TEST_CASE("hashes give their published values", "[util]") {
    // FNV-1a 64-bit test vectors (Fowler, Noll, Vo).
    CHECK(fnv1a("", kFnv1aBasis) == 0xcbf29ce484222325ull);
    CHECK(fnv1a("a", kFnv1aBasis) == 0xaf63dc4c8601ec8cull);
    CHECK(fnv1a("foobar", kFnv1aBasis) == 0x85944171f73967e8ull);
    // The keys' basis is the one cache files were written with.
    CHECK(fnv1a("") == 1469598103934665603ull);
    // Continuing a hash is hashing the concatenation.
    CHECK(fnv1a("bar", fnv1a("foo")) == fnv1a("foobar"));
    // lowbias32 fixes 0 and spreads neighbours far apart.
    CHECK(hash32(0) == 0u);
    CHECK(hash32(1) != hash32(2));
    CHECK(unitFloat(0xffffffffu) < 1.0f);
    CHECK(unitFloat(0) == 0.0f);
    // Children of one parent differ, and keys do not commute.
    CHECK(mixKey(7, 1) != mixKey(7, 2));
    CHECK(mixKey(1, 7) != mixKey(7, 1));
    CHECK(kPi == Approx(3.14159265358979));
}

TEST_CASE("parallel loops visit every item once", "[util]") {
    std::vector<std::atomic<int>> seen(10000);
    parallel::forEach(0, seen.size(), [&](size_t i) { ++seen[i]; });
    parallel::forChunks(0, seen.size(), 64, [&](size_t a, size_t b) {
        for (size_t i = a; i < b; ++i) ++seen[i];
    });
    for (auto& s : seen) REQUIRE(s == 2);
    // Work that feeds itself: a binary tree of depth 10 has 2^11 - 1 nodes.
    std::atomic<int> nodes{0};
    parallel::withThreads(2, [&] {
        parallel::feed(std::vector<int>{0}, [&](int depth, auto add) {
            ++nodes;
            if (depth < 10) {
                add(depth + 1);
                add(depth + 1);
            }
        });
    });
    CHECK(nodes == 2047);
    parallel::OnceFlag once;
    std::atomic<int> made{0};
    parallel::forEach(0, 100, [&](size_t) { parallel::callOnce(once, [&] { ++made; }); });
    CHECK(made == 1);
}

TEST_CASE("warnings once per key, from any thread, to the installed diagnostics", "[util]") {
    std::ostringstream out;
    Diagnostics diag(&out);
    std::atomic<int> sunk{0};
    diag.setSink([&](const Diagnostic&) { ++sunk; });
    parallel::forEach(0, 64, [&](size_t i) {
        diag.warnOnce(ErrorCode::Unimplement, SourceLoc{}, "the same thing");
        diag.warnOnce("key " + std::to_string(i % 2), ErrorCode::Unimplement, SourceLoc{},
                      "two keys");
    });
    CHECK(sunk == 3);
    CHECK(diag.warningCount() == 3);

    Diagnostics* before = setRuntimeDiagnostics(&diag);
    auto file = std::make_shared<const std::string>("wood.sl");
    parallel::forEach(0, 16, [&](size_t) {
        runtimeWarningOnce(SourceLoc{file, 12, 5}, "texture \"oak.tx\" not found; black");
    });
    setRuntimeDiagnostics(before);
    CHECK(sunk == 4);
    CHECK(out.str().find("wood.sl:12:5: warning: texture \"oak.tx\" not found; black") !=
          std::string::npos);
}

TEST_CASE("a collecting Diagnostics keeps what it is told and prints nothing", "[util]") {
    Diagnostics diag{Collect{3}};
    auto file = std::make_shared<const std::string>("t.sl");
    diag.error(SourceLoc{file, 2, 7}, "expected ';'");
    diag.warning(SourceLoc{file, 3, 1}, "unused variable 'x'");
    for (int i = 0; i < 4; ++i) diag.error(SourceLoc{file, 10 + i, 1}, "again");
    CHECK(diag.errorCount() == 5);
    CHECK(diag.warningCount() == 1);
    REQUIRE(diag.kept().size() == 3);
    CHECK(diag.kept()[0].code == ErrorCode::Syntax);
    CHECK(diag.lines()[0] == "t.sl:2:7: error: expected ';'");
    CHECK(diag.lines()[1] == "t.sl:3:1: warning: unused variable 'x'");
    CHECK(diag.text() ==
          "t.sl:2:7: error: expected ';'\nt.sl:3:1: warning: unused variable 'x'\n"
          "t.sl:10:1: error: again\n3 more not shown\n");
}
