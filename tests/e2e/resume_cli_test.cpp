// End-to-end: `sph run --resume OUT` after the sph process was killed outright (SIGKILL, no
// chance to tidy up) writes the frames an uninterrupted run writes, byte for byte; and what
// --resume refuses, with status 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using sph::test::kSource;
using sph::test::kSph;
using sph::test::Result;
using sph::test::run;
using sph::test::slurp;

// Every file under OUT but the log and case.json (which say when the run went, not what it
// computed): relative path -> bytes.
std::map<std::string, std::string> contents(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    const std::string rel = fs::relative(e.path(), out).string();
    if (e.is_regular_file() && rel != "log.txt" && rel != "case.json") m[rel] = slurp(e.path());
  }
  return m;
}

class ResumeCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = sph::test::fresh_test_dir("sph_e2e_resume_"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// The dam break's 8192 particles for 20 frames of 1 ms (about 340 steps), a checkpoint every 5.
const std::string kArgs =
    " --quiet --threads 1 --set time.end=0.02 --set time.frame_interval=0.001"
    " --set output.checkpoint_every=5";

TEST_F(ResumeCli, ResumeAfterSigkillWritesTheUninterruptedBytes) {
  const std::string dam = (kSource / "cases/dam_break.json").string();
  const fs::path ref = dir_ / "ref", out = dir_ / "out";
  ASSERT_EQ(run(kSph + " run " + dam + " -o " + ref.string() + kArgs).status, 0);

  // Killed once frame 7 is written: two frames after the checkpoint at frame 5, three before
  // the next one (about 50 steps of margin for the kill to land).
  const std::string frame7 = (out / "particles/000007.vtp").string();
  const Result killed =
      run("sh -c '" + kSph + " run " + dam + " -o " + out.string() + kArgs +
          " & pid=$!; i=0; while [ ! -e " + frame7 +
          " ] && [ $i -lt 6000 ]; do sleep 0.01; i=$((i+1)); done; kill -KILL $pid; wait $pid'");
  ASSERT_EQ(killed.status, 128 + SIGKILL) << "the run was not killed: " << killed.out;
  ASSERT_TRUE(fs::exists(out / "checkpoints/000005.ckpt"));
  ASSERT_FALSE(fs::exists(out / "particles/000020.vtp")) << "the run had ended: no test";
  ASSERT_FALSE(fs::exists(out / "checkpoints/000010.ckpt")) << "killed too late for this test";

  const Result resumed = run(kSph + " run --resume " + out.string() + " --threads 2");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("000005.ckpt (frame 5"), std::string::npos) << resumed.out;
  // Frame 6 at least (7 too, unless the kill came before its .pvd entry; a temporary of 8 if it
  // came mid-write).
  EXPECT_NE(resumed.out.find("file(s) written after the checkpoint"), std::string::npos)
      << resumed.out;

  // Every frame, the collection and the checkpoints are those of the run never interrupted;
  // nothing else is left (no temporary of the killed process). Two separate processes writing
  // the same bytes also shows that no file holds a time stamp.
  const auto a = contents(ref), b = contents(out);
  std::string names_a, names_b;
  for (const auto& [k, v] : a) names_a += k + " ";
  for (const auto& [k, v] : b) names_b += k + " ";
  ASSERT_EQ(names_b, names_a);
  int frames = 0;
  for (const auto& [k, v] : a) {
    EXPECT_TRUE(v == b.at(k)) << k << " differs from the uninterrupted run's";
    frames += k.rfind("particles/", 0) == 0;
  }
  EXPECT_EQ(frames, 21);
  // The log tells the whole story: the first run's lines, then the resumed run's.
  const std::string log = slurp(out / "log.txt");
  EXPECT_LT(log.find("sph "), log.find("resuming case dam_break")) << log;
  EXPECT_NE(log.find("done:"), std::string::npos) << log;
  // Its summary keeps the whole run's totals apart from this part's steps and time.
  EXPECT_NE(resumed.out.find("steps and 21 frames in all; this resumed part "), std::string::npos)
      << resumed.out;
  // Resuming a run that has ended steps nothing and says so (no rate of 0 particle-steps/s).
  const Result again = run(kSph + " run --resume " + out.string());
  ASSERT_EQ(again.status, 0) << again.out;
  EXPECT_NE(again.out.find("this resumed part 0 steps"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("nothing left to step"), std::string::npos) << again.out;
  EXPECT_EQ(again.out.find("particle-steps/s"), std::string::npos) << again.out;
}

TEST_F(ResumeCli, WhatResumeRefusesIsBadInput) {
  const std::string seed = (kSource / "cases/seed_box.json").string();
  const fs::path out = dir_ / "out";
  ASSERT_EQ(run(kSph + " run " + seed + " -o " + out.string() +
                " --quiet --set time.end=0.3 --set output.checkpoint_every=2")
                .status,
            0);
  auto expect_2 = [&](const std::string& args, const std::string& says) {
    const Result r = run(kSph + " run " + args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(says), std::string::npos) << args << ": " << r.out;
  };
  // --resume continues OUT/case.json as it is: no other case, folder or override with it.
  expect_2(seed + " --resume " + out.string(), "excludes");
  expect_2(seed + " --resume " + out.string(), "error: ");  // the command line's own errors too
  expect_2("--resume " + out.string() + " --set time.end=1", "excludes");
  expect_2("--resume " + out.string() + " -o " + (dir_ / "x").string(), "excludes");
  expect_2("--quiet", "needs a case file, or --resume OUT");
  expect_2("--resume " + (dir_ / "nowhere").string(), "no such folder");
  const Result help = run(kSph + " run --help");
  EXPECT_NE(help.out.find("--resume"), std::string::npos) << help.out;

  // A changed case.json is named, key by key.
  const std::string resolved = slurp(out / "case.json");
  std::string changed = resolved;
  const std::size_t at = changed.find("\"end\": 0.3");
  ASSERT_NE(at, std::string::npos) << resolved;
  changed.replace(at, 10, "\"end\": 0.5");
  std::ofstream(out / "case.json", std::ios::trunc) << changed;
  expect_2("--resume " + out.string(), "changed: time.end");
  std::ofstream(out / "case.json", std::ios::trunc) << resolved;
  EXPECT_EQ(run(kSph + " run --resume " + out.string() + " --quiet").status, 0);

  // Damaged checkpoints: each is named with what is wrong.
  for (const auto& e : fs::directory_iterator(out / "checkpoints")) {
    std::string b = slurp(e.path());
    b[b.size() / 2] ^= 0x40;
    std::ofstream(e.path(), std::ios::binary | std::ios::trunc) << b;
  }
  expect_2("--resume " + out.string(), "CRC-32");
  // Newest first: every one but the oldest says an older one is tried; the oldest, that none is
  // left.
  {
    const Result r = run(kSph + " run --resume " + out.string());
    const std::size_t last = r.out.rfind("warning: ");
    ASSERT_NE(last, std::string::npos) << r.out;
    EXPECT_NE(r.out.find("no older checkpoint is left", last), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("trying an older checkpoint", last), std::string::npos) << r.out;
  }
  fs::remove_all(out / "checkpoints");
  expect_2("--resume " + out.string(), "no checkpoint");
  fs::remove(out / "case.json");
  expect_2("--resume " + out.string(), "case.json: missing");
}

}  // namespace
