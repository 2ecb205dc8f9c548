// What create_context was asked for, and when the backend that runs counts as a fallback
// (gl/context.h): the rules on recorded attempts, then on this machine, where egl-gbm has no render
// node (it skips where one works) and egl-surfaceless is llvmpipe.
#include <gtest/gtest.h>

#include "gl/context.h"

namespace envmap::gl {
namespace {

BackendAttempt broken(const std::string& name) { return {name, name + ": eglInitialize failed", false}; }
BackendAttempt absent(const std::string& name) { return {name, name + ": no such device", true}; }

// create_context for a named backend, with or without the fallback to the ones after it: the two
// choices the ContextSelect rules below are about.
Result<std::unique_ptr<Context>> create_named(const std::string& backend, bool fallback) {
  ContextOptions options;
  options.backend = backend;
  options.fallback = fallback;
  return create_context(options);
}

TEST(BackendSelection, AutoPassingOverAbsentBackendsIsNoFallback) {
  BackendSelection s{.requested = "auto", .failed = {absent("egl-device"), absent("egl-gbm")}};
  EXPECT_FALSE(s.fell_back());
  EXPECT_EQ(s.fallback_reason(), "");
}

TEST(BackendSelection, AutoAfterABackendThatIsThereAndBrokeIsAFallback) {
  BackendSelection s{.requested = "auto",
                     .failed = {absent("egl-device"), absent("egl-gbm"), broken("egl-surfaceless")}};
  EXPECT_TRUE(s.fell_back());
  // Every backend tried, in order, the absent ones marked as such.
  EXPECT_EQ(s.fallback_reason(),
            "egl-device: no such device (not on this machine); egl-gbm: no such device (not on this machine); "
            "egl-surfaceless: eglInitialize failed");
}

TEST(BackendSelection, ANamedBackendThatFailedIsAFallbackEvenWhenAbsent) {
  EXPECT_TRUE((BackendSelection{.requested = "egl-gbm", .failed = {absent("egl-gbm")}}.fell_back()));
  EXPECT_FALSE((BackendSelection{.requested = "egl-gbm", .failed = {}}.fell_back()));
}

TEST(ContextSelect, NamedBackendWithoutFallbackFailsWithItsOwnError) {
  Result<std::unique_ptr<Context>> ctx = create_named("egl-gbm", /*fallback=*/false);
  if (ctx) GTEST_SKIP() << "egl-gbm works here: " << ctx.value()->describe();
  EXPECT_EQ(ctx.error().message.rfind("egl-gbm: ", 0), 0u) << ctx.error().message;
}

TEST(ContextSelect, NamedBackendWithFallbackRecordsWhatFailed) {
  Result<std::unique_ptr<Context>> ctx = create_named("egl-gbm", /*fallback=*/true);
  if (!ctx) GTEST_SKIP() << "no GL backend here: " << ctx.error().message;
  if (ctx.value()->backend_name() == "egl-gbm") GTEST_SKIP() << "egl-gbm works here: no fallback to see";
  const BackendSelection& s = ctx.value()->selection();
  EXPECT_EQ(s.requested, "egl-gbm");
  ASSERT_FALSE(s.failed.empty());
  EXPECT_EQ(s.failed.front().backend, "egl-gbm");
  EXPECT_TRUE(s.fell_back());
  EXPECT_EQ(s.fallback_reason().rfind("egl-gbm: ", 0), 0u) << s.fallback_reason();
  // Only the backends after egl-gbm in the auto order: never egl-device.
  for (const BackendAttempt& a : s.failed) EXPECT_NE(a.backend, "egl-device");
  EXPECT_NE(ctx.value()->backend_name(), "egl-device");
}

TEST(ContextSelect, TheBackendAskedForRunningIsNoFallback) {
  Result<std::unique_ptr<Context>> ctx = create_named("egl-surfaceless", /*fallback=*/true);
  if (!ctx) GTEST_SKIP() << ctx.error().message;
  if (ctx.value()->backend_name() != "egl-surfaceless") GTEST_SKIP() << "egl-surfaceless fails here";
  EXPECT_EQ(ctx.value()->selection().requested, "egl-surfaceless");
  EXPECT_TRUE(ctx.value()->selection().failed.empty());
  EXPECT_FALSE(ctx.value()->selection().fell_back());
}

}  // namespace
}  // namespace envmap::gl
