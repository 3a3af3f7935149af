// The real atom-health binary as a subprocess (issue 12 item 19): --timeout 1e300 used to hang
// (the deadline overflowed into "wait forever"); every --timeout outside (0, 86400] s is now a
// flag error naming --timeout, a sane one still bounds the wait, and a failed stdout write is an
// error rather than exit 0.
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "tests/server/test_server.h"
#include "tests/testing/subprocess.h"

namespace atom {
namespace {

using std::chrono::seconds;

class HealthCliTest : public ::testing::Test {
 protected:
  int Run(std::vector<std::string> args, std::filesystem::path stdout_path = {}) {
    args.insert(args.begin(), ATOM_HEALTH_PATH);
    if (stdout_path.empty()) stdout_path = dir_ / "stdout";
    testing::Child child = testing::Spawn(args, dir_ / "stderr", {.stdout_path = stdout_path});
    if (child.pid < 0) return -2;
    close(child.stdout_fd);
    return testing::WaitExit(child.pid, seconds(30));
  }
  std::string Stderr() const { return dir_.Read("stderr"); }
  testing::ScratchDir dir_{"atom-health-cli-test"};
};

TEST_F(HealthCliTest, TimeoutsOutsideZeroToOneDayAreFlagErrorsNamingTheFlag) {
  // 127.0.0.1:1 refuses connections: with wait_for_ready a probe waits out its whole timeout.
  for (const char* timeout : {"1e300", "1e400", "nan", "inf", "-inf", "0", "-1", "86401", "abc"}) {
    SCOPED_TRACE(timeout);
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(Run({"--address", "127.0.0.1:1", "--timeout", timeout}), 2) << Stderr();
    EXPECT_LT(std::chrono::steady_clock::now() - start, seconds(10));
    EXPECT_TRUE(absl::StrContains(Stderr(), "--timeout")) << Stderr();
  }
}

TEST_F(HealthCliTest, AValidTimeoutStillBoundsTheWait) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(Run({"--address", "127.0.0.1:1", "--timeout", "0.3"}), 1) << Stderr();
  EXPECT_LT(std::chrono::steady_clock::now() - start, seconds(10));
}

TEST_F(HealthCliTest, ServingIsReportedAndAFullStdoutIsAnError) {
  auto server = testing::TestServer::Start();
  ASSERT_NE(server, nullptr);
  const std::string address = server->server->address();
  ASSERT_EQ(Run({"--address", address, "--timeout", "86400"}), 0) << Stderr();
  EXPECT_TRUE(absl::StrContains(dir_.Read("stdout"), "SERVING")) << dir_.Read("stdout");
  EXPECT_EQ(Run({"--address", address}, "/dev/full"), 1) << Stderr();
  EXPECT_TRUE(absl::StrContains(Stderr(), "stdout")) << Stderr();
}

}  // namespace
}  // namespace atom
