// Output faults: an unwritable or a full output folder is a failure while running (exit 1, one
// line naming the path) that leaves nothing partial behind: no temporary file, no short frame or
// mesh published, every output left is whole.
//
// How the faults are made (tests may run as root, where permissions do not stop writes):
// - unwritable: (1) an output path whose parent is a regular file (ENOTDIR, works for anyone);
//   (2) a folder chmod 0500, used only when that really stops this process writing (not root);
//   (3) a read-only tmpfs (EROFS), when this process may mount (root in a container or VM).
// - full: (1) a small tmpfs (ENOSPC), when this process may mount; (2) always, a file-size limit
//   (setrlimit RLIMIT_FSIZE with SIGXFSZ ignored, so writes past it fail with EFBIG) on the tait
//   process: the same short-write path as a full disk, without privileges. /dev/full is no
//   substitute: tait writes every output to a temporary file beside it and renames it into place,
//   so a target of /dev/full would only replace the device node by a file.
#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <memory>
#include <vector>

#include "bad_input_support.h"
#include "tait/atomic_file.h"

namespace tait {
namespace {

namespace fs = std::filesystem;
using test::expect_error;
using test::FolderSnapshot;
using test::q;

// 11 frames of 8 particles (about 12 KB each).
const std::string kScene = R"({
  "name": "bad_output",
  "container": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]},
  "particle_spacing": 0.04,
  "fluid": [{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}],
  "material": {"rest_density": 1000, "speed_of_sound": 10},
  "effects": ["gravity", "pressure", "walls"],
  "time": {"duration": 0.2, "fps": 50}
})";

/// A tmpfs mounted for the lifetime of the object (unmounted first thing in the destructor).
class TmpfsMount {
public:
  TmpfsMount(const fs::path& at, const std::string& options, bool read_only) : at_(at) {
    fs::create_directories(at);
    ok_ = ::mount("tmpfs", at.c_str(), "tmpfs", read_only ? MS_RDONLY : 0, options.c_str()) == 0;
  }
  ~TmpfsMount() {
    if (ok_) ::umount2(at_.c_str(), MNT_DETACH);
  }
  bool ok() const { return ok_; }

private:
  fs::path at_;
  bool ok_ = false;
};

/// Runs tait with its file-size limit set to `max_file_bytes` (RLIMIT_FSIZE, SIGXFSZ ignored).
test::CommandResult run_tait_with_file_limit(const std::vector<std::string>& args,
                                             const std::string& scratch, rlim_t max_file_bytes) {
  const std::string out = scratch + "/.stdout", err = scratch + "/.stderr";
  // Everything is prepared before fork: the child only makes async-signal-safe calls.
  const std::string binary = std::string(TAIT_BINARY_DIR) + "/bin/tait";
  std::vector<char*> argv{const_cast<char*>(binary.c_str())};
  for (const std::string& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const rlimit limit{max_file_bytes, max_file_bytes};
  const pid_t pid = fork();
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int n = ::open("/dev/null", O_RDONLY);
    ::dup2(n, 0), ::dup2(o, 1), ::dup2(e, 2);
    ::signal(SIGXFSZ, SIG_IGN); // ignored signals stay ignored across exec
    ::setrlimit(RLIMIT_FSIZE, &limit);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  test::CommandResult result;
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  result.out = test::slurp(out);
  result.err = test::slurp(err);
  fs::remove(out);
  fs::remove(err);
  return result;
}

/// No temporary file anywhere under `folder`.
void expect_no_temporaries(const fs::path& folder, const std::string& what) {
  if (!fs::exists(folder)) return;
  for (const auto& entry : fs::recursive_directory_iterator(folder))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos)
        << what << ": temporary file left: " << entry.path();
}

/// Every frame file under `cache` reads back whole; returns how many there are.
int expect_whole_frames(const fs::path& cache_dir, const std::string& what) {
  int frames = 0;
  if (!fs::exists(cache_dir)) return 0;
  for (const auto& [index, path] : cache::list_frames(cache_dir.string())) {
    EXPECT_NO_THROW(cache::read_frame(path)) << what << ": frame " << index << " is not whole";
    ++frames;
  }
  return frames;
}

class BadOutput : public ::testing::Test {
protected:
  void SetUp() override {
    scene_ = dir_.file("scene.json");
    write_file_atomically(scene_, kScene);
    frame_ = dir_.file("frame_00000.vdb");
    cache::write_frame(frame_, test::random_frame(300));
    blocker_ = dir_.file("a_regular_file");
    write_file_atomically(blocker_, "not a folder");
  }
  test::ScratchDir dir_{"bad_output"};
  std::string scene_, frame_, blocker_;
};

TEST_F(BadOutput, OutputUnderARegularFile) {
  const std::string out = blocker_ + "/out";
  auto r =
      test::run_tait("simulate " + q(scene_) + " -o " + q(out) + " --quiet", dir_.path().string());
  std::cout << "[simulate] exit " << r.status << ": " << r.err;
  expect_error(r, 1, {out, "cannot create the output folder", "Not a directory"}, "simulate");
  r = test::run_tait("reconstruct " + q(frame_) + " -o " + q(out) + " --quiet",
                     dir_.path().string());
  std::cout << "[reconstruct] exit " << r.status << ": " << r.err;
  expect_error(r, 1, {out, "cannot create the output folder", "Not a directory"}, "reconstruct");
  r = test::run_tait("export-particles " + q(frame_) + " -o " + q(out + ".ply"),
                     dir_.path().string());
  std::cout << "[export-particles] exit " << r.status << ": " << r.err;
  expect_error(r, 1, {out + ".ply"}, "export-particles");
  EXPECT_EQ(test::slurp(blocker_), "not a folder");
  expect_no_temporaries(dir_.path(), "under a regular file");
}

TEST_F(BadOutput, ReadOnlyFolder) {
  const fs::path locked = dir_.path() / "locked";
  fs::create_directories(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  const bool chmod_works = ::access(locked.c_str(), W_OK) != 0;
  std::unique_ptr<TmpfsMount> read_only;
  if (!chmod_works) {
    // Root: permissions do not apply. A read-only tmpfs does, when we may mount one.
    fs::permissions(locked, fs::perms::owner_all);
    read_only = std::make_unique<TmpfsMount>(locked, "size=64k", /*read_only=*/true);
    if (!read_only->ok())
      GTEST_SKIP() << "running as root without mount rights: no read-only "
                      "folder to test (OutputUnderARegularFile still runs)";
  }
  std::cout << "read-only folder made by " << (chmod_works ? "chmod 0500" : "read-only tmpfs")
            << "\n";
  const FolderSnapshot before = FolderSnapshot::of(locked);
  auto r =
      test::run_tait("simulate " + q(scene_) + " -o " + q((locked / "run").string()) + " --quiet",
                     dir_.path().string());
  std::cout << "[simulate] exit " << r.status << ": " << r.err;
  expect_error(r, 1, {(locked / "run").string()}, "simulate into a read-only folder");
  r = test::run_tait("reconstruct " + q(frame_) + " -o " + q(locked.string()) + " --quiet",
                     dir_.path().string());
  std::cout << "[reconstruct] exit " << r.status << ": " << r.err;
  expect_error(r, 1, {locked.string()}, "reconstruct into a read-only folder");
  EXPECT_TRUE(before == FolderSnapshot::of(locked));
  read_only.reset();
  fs::permissions(locked, fs::perms::owner_all);
}

// Checks a simulate that ran out of room: exit 1, one line naming the cache folder, no
// temporary file, every frame left whole. Returns the number of frames left.
int expect_clean_simulate_failure(const test::CommandResult& r, const fs::path& out,
                                  const std::string& what) {
  std::cout << "[" << what << "] exit " << r.status << ": " << r.err;
  expect_error(r, 1, {(out / "cache").string()}, what);
  expect_no_temporaries(out, what);
  const int frames = expect_whole_frames(out / "cache", what);
  std::cout << "[" << what << "] whole frames left: " << frames << "\n";
  return frames;
}

TEST_F(BadOutput, FullDiskTmpfs) {
  const fs::path mount_point = dir_.path() / "small";
  // 48 KiB: three or four of the scene's 12 KB frames, then the disk is full.
  TmpfsMount small(mount_point, "size=48k", false);
  if (!small.ok()) GTEST_SKIP() << "cannot mount a tmpfs here; FileSizeLimit covers the case";
  const fs::path out = mount_point / "run";
  auto r = test::run_tait("simulate " + q(scene_) + " -o " + q(out.string()) + " --quiet",
                          dir_.path().string());
  const int frames = expect_clean_simulate_failure(r, out, "simulate onto a full tmpfs");
  EXPECT_GE(frames, 1);
  EXPECT_LT(frames, 11);

  // Meshing onto the (still full) disk.
  const fs::path meshes = mount_point / "meshes";
  for (const char* format : {"ply", "glb"}) {
    r = test::run_tait("reconstruct " + q(frame_) + " -o " + q(meshes.string()) +
                           " --quiet --force --format " + format,
                       dir_.path().string());
    std::cout << "[reconstruct " << format << " onto a full tmpfs] exit " << r.status << ": "
              << r.err;
    expect_error(r, 1, {meshes.string()}, std::string("reconstruct ") + format + " onto full");
    expect_no_temporaries(mount_point, "reconstruct onto full");
    EXPECT_FALSE(fs::exists(meshes / (std::string("frame_00042.") + format)));
  }
}

TEST_F(BadOutput, FileSizeLimit) {
  // 4 KB per file: no cache frame fits (each is about 12 KB), so every frame write fails part
  // way; before the fix OpenVDB's short files were published as frames.
  const fs::path out = dir_.path() / "limited";
  auto r = run_tait_with_file_limit({"simulate", scene_, "-o", out.string(), "--quiet"},
                                    dir_.path().string(), 4096);
  EXPECT_EQ(expect_clean_simulate_failure(r, out, "simulate with a 4 KB file limit"), 0);
  EXPECT_NE(r.err.find("frame_00000.vdb"), std::string::npos) << r.err;

  for (const char* format : {"ply", "glb"}) {
    const fs::path meshes = dir_.path() / (std::string("meshes_") + format);
    r = run_tait_with_file_limit(
        {"reconstruct", frame_, "-o", meshes.string(), "--quiet", "--format", format},
        dir_.path().string(), 1024);
    std::cout << "[reconstruct " << format << " with a 1 KB file limit] exit " << r.status << ": "
              << r.err;
    expect_error(r, 1, {meshes.string()}, std::string("reconstruct ") + format + " limited");
    expect_no_temporaries(meshes, "reconstruct limited");
    EXPECT_FALSE(fs::exists(meshes / (std::string("frame_00042.") + format)));
  }
}

// OBJ and STL go through assimp, whose file writer does not check its stream: a short write
// (full disk, file-size limit) used to publish a truncated mesh with exit 0. They are now
// exported to memory and written by tait's checked atomic writer.
TEST_F(BadOutput, FileSizeLimitObjStl) {
  for (const char* format : {"obj", "stl"}) {
    const fs::path meshes = dir_.path() / (std::string("meshes_") + format);
    const auto r = run_tait_with_file_limit(
        {"reconstruct", frame_, "-o", meshes.string(), "--quiet", "--format", format},
        dir_.path().string(), 1024);
    expect_error(r, 1, {meshes.string()}, std::string("reconstruct ") + format + " limited");
    EXPECT_FALSE(fs::exists(meshes / (std::string("frame_00042.") + format)));
  }
}

} // namespace
} // namespace tait
