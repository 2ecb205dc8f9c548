// The installed kiosk files: `cmake --install --component kiosk` into a DESTDIR, the layout, then
// systemd's own tools on the result: systemd-analyze verify, systemd-analyze security (score checked
// against the 2.0 target), systemd-sysusers / systemd-tmpfiles as the package's postinst runs them,
// and what debian/ declares.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "kiosk_test_support.h"

namespace fs = std::filesystem;
using kiosk_test::run;

namespace {

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Stages the kiosk component once per process.
const fs::path& staged() {
  static const fs::path root = [] {
    const fs::path destdir = kiosk_test::fresh_dir("destdir");
    const auto r = run("DESTDIR='" + destdir.string() + "' cmake --install '" + kiosk_test::binary_dir().string() +
                       "' --component kiosk --prefix /usr");
    EXPECT_EQ(r.status, 0) << r.output;
    return destdir;
  }();
  return root;
}

}  // namespace

TEST(InstallLayout, KioskFilesLandWhereSystemdAndDebianLookForThem) {
  const fs::path& d = staged();
  for (const char* f : {"usr/lib/systemd/system/envmapd.service", "usr/lib/systemd/system/envmapd.socket",
                        "usr/lib/sysusers.d/envmapd.conf", "usr/lib/tmpfiles.d/envmapd.conf",
                        "usr/lib/tmpfiles.d/envmapd-hugepages.conf", "usr/share/envmapd/envmapd.toml.example",
                        "usr/share/doc/envmapd/envmapd.toml.example", "usr/share/doc/envmapd/README.systemd.md"})
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  const std::string unit = read_file(d / "usr/lib/systemd/system/envmapd.service");
  EXPECT_NE(unit.find("ExecStart=/usr/bin/envmapd --config /etc/envmapd/envmapd.toml"), std::string::npos);
}

TEST(InstallLayout, AnotherPrefixGetsItsOwnExecStart) {
  const fs::path destdir = kiosk_test::fresh_dir("destdir-opt");
  const auto r = run("DESTDIR='" + destdir.string() + "' cmake --install '" + kiosk_test::binary_dir().string() +
                     "' --component kiosk --prefix /opt/envmapd");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string unit = read_file(destdir / "opt/envmapd/lib/systemd/system/envmapd.service");
  EXPECT_NE(unit.find("ExecStart=/opt/envmapd/bin/envmapd "), std::string::npos) << unit;
}

TEST(SystemdUnits, Verify) {
  if (!kiosk_test::have_program("systemd-analyze")) GTEST_SKIP() << "systemd-analyze missing";
  // verify checks that ExecStart= is executable. The staged unit names /usr/bin/envmapd, which is not
  // installed on a build machine, so a copy points at the built daemon (or, when it is not built, a
  // placeholder); everything else is verified as installed.
  const fs::path dir = kiosk_test::fresh_dir("verify");
  fs::path exe = kiosk_test::binary_dir() / "daemon/server/envmapd";
  if (!fs::exists(exe)) {
    exe = dir / "envmapd";
    std::ofstream(exe) << "#!/bin/sh\nexit 0\n";
    fs::permissions(exe, fs::perms::owner_all);
  }
  std::string unit = read_file(staged() / "usr/lib/systemd/system/envmapd.service");
  unit = std::regex_replace(unit, std::regex("ExecStart=/usr/bin/envmapd"), "ExecStart=" + exe.string());
  std::ofstream(dir / "envmapd.service") << unit;
  fs::copy_file(staged() / "usr/lib/systemd/system/envmapd.socket", dir / "envmapd.socket");
  const auto r = run("systemd-analyze verify '" + (dir / "envmapd.socket").string() + "' '" +
                     (dir / "envmapd.service").string() + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("envmapd"), std::string::npos) << "warnings about our units:\n" << r.output;
}

TEST(SystemdUnits, SecurityScoreAtMostTwo) {
  if (!kiosk_test::have_program("systemd-analyze")) GTEST_SKIP() << "systemd-analyze missing";
  const fs::path unit = staged() / "usr/lib/systemd/system/envmapd.service";
  const auto r = run("systemd-analyze security --no-pager --offline=true '" + unit.string() + "'");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("Overall exposure level for envmapd.service: ([0-9.]+)")))
      << r.output;
  const double score = std::stod(m[1]);
  std::cout << "systemd-analyze security --offline=true: envmapd.service exposure " << m[1] << "\n";
  RecordProperty("exposure", m[1].str());
  EXPECT_LE(score, 2.0) << r.output;
}

TEST(SystemdUnits, SysusersAndTmpfilesCreateUserGroupAndSocketDirectory) {
  if (!kiosk_test::have_program("systemd-sysusers") || !kiosk_test::have_program("systemd-tmpfiles"))
    GTEST_SKIP() << "systemd-sysusers / systemd-tmpfiles missing";
  // A root of its own, with the staged snippets: the postinst's two commands, without touching /etc.
  const fs::path root = kiosk_test::fresh_dir("sysroot");
  fs::create_directories(root / "etc");
  fs::copy(staged() / "usr", root / "usr", fs::copy_options::recursive);
  auto r = run("systemd-sysusers --root='" + root.string() + "' envmapd.conf");  // a name: searched under --root
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(root / "etc/passwd").find("envmapd:x:"), std::string::npos);
  EXPECT_NE(read_file(root / "etc/group").find("envmapd:x:"), std::string::npos);
  r = run("systemd-tmpfiles --root='" + root.string() + "' --create envmapd.conf");
  EXPECT_EQ(r.status, 0) << r.output;
  const fs::path run_dir = root / "run/envmapd";
  ASSERT_TRUE(fs::is_directory(run_dir)) << r.output;
  EXPECT_EQ(fs::status(run_dir).permissions() & fs::perms::all,
            fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec);
  // The huge-page snippet writes "advise" into an existing shmem_enabled (a stand-in under the root)
  // and leaves a root without one alone.
  const fs::path thp = root / "sys/kernel/mm/transparent_hugepage";
  r = run("systemd-tmpfiles --root='" + root.string() + "' --create envmapd-hugepages.conf");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(thp / "shmem_enabled"));
  fs::create_directories(thp);
  std::ofstream(thp / "shmem_enabled") << "never\n";
  r = run("systemd-tmpfiles --root='" + root.string() + "' --create envmapd-hugepages.conf");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_file(thp / "shmem_enabled").substr(0, 6), "advise");
}

// The Debian packaging (debian/, built by `scripts/dev package`): what the daemon's package must
// carry for a minimal system, checked without building it.
TEST(Packaging, DebianPackagesDeclareWhatAMinimalSystemLacks) {
  const fs::path debian = kiosk_test::source_dir() / "debian";
  const std::string control = read_file(debian / "control");
  for (const char* package :
       {"envmapd", "libenvmapd-client0.4", "libenvmapd-client-dev", "envmapd-tools", "python3-envmapd-client"})
    EXPECT_NE(control.find(std::string("\nPackage: ") + package + "\n"), std::string::npos) << package;
  // Without Mesa's DRI drivers EGL finds no swrast and the daemon falls back to OSMesa.
  EXPECT_NE(control.find("libgl1-mesa-dri"), std::string::npos);
  EXPECT_NE(fs::status(debian / "rules").permissions() & fs::perms::owner_exec, fs::perms::none);
  const fs::path postinst = debian / "envmapd.postinst";
  const auto r = run("sh -n '" + postinst.string() + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(postinst).find("#DEBHELPER#"), std::string::npos) << "debhelper's snippets";
  // procps (/bin/kill) is not in minimal images: the unit must reload without it.
  const std::string unit = read_file(kiosk_test::source_dir() / "systemd/envmapd.service");
  EXPECT_EQ(unit.find("ExecReload=/bin/kill"), std::string::npos);
  EXPECT_EQ(unit.find("ExecReload=/usr/bin/kill"), std::string::npos);
}
