// Frame ranges, the frames-in-flight batch, and progress output on a terminal versus a pipe.
#include <gtest/gtest.h>

#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "batch.h"
#include "common.h"
#include "frames.h"
#include "tait/errors.h"

namespace tait {
namespace {

using cli::FrameRange;

std::vector<int> expand(const FrameRange& range, int up_to) {
  std::vector<int> frames;
  for (int f = 0; f <= up_to; ++f)
    if (range.contains(f)) frames.push_back(f);
  return frames;
}

TEST(FrameRange, InclusiveAtBothEnds) {
  EXPECT_EQ(expand(cli::parse_frame_range("0:5"), 100), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(expand(cli::parse_frame_range("2:10:3"), 100), (std::vector<int>{2, 5, 8}));
  EXPECT_EQ(expand(cli::parse_frame_range("7"), 100), (std::vector<int>{7}));
  EXPECT_EQ(expand(cli::parse_frame_range("3:3"), 100), (std::vector<int>{3}));
  EXPECT_EQ(expand(cli::parse_frame_range(" 1 : 9 : 4 "), 100), (std::vector<int>{1, 5, 9}));
}

TEST(FrameRange, BadRangesAreInputErrors) {
  for (const char* text : {"5:2", "1:4:0", "1:4:-2", "a:b", "-1:3", "", "1:2:3:4", "1:", ":4",
                           "99999999999:99999999999"})
    EXPECT_THROW(cli::parse_frame_range(text), InputError) << "'" << text << "'";
  try {
    cli::parse_frame_range("9:3");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("inverted"), std::string::npos) << e.what();
  }
}

TEST(FrameRange, SelectionOfAvailableFrames) {
  const std::vector<std::pair<int, std::string>> available = {
      {0, "a"}, {1, "b"}, {2, "c"}, {4, "e"}, {6, "g"}};
  const auto selected = cli::select_frames(available, cli::parse_frame_range("1:6:2"), "cache");
  ASSERT_EQ(selected.size(), 1u); // frames 1, 3, 5 asked; only 1 exists
  EXPECT_EQ(selected[0].first, 1);
  EXPECT_EQ(cli::select_frames(available, std::nullopt, "cache").size(), available.size());
  EXPECT_THROW(cli::select_frames(available, cli::parse_frame_range("7:9"), "cache"), InputError);
  EXPECT_THROW(cli::select_frames({}, std::nullopt, "cache"), InputError);
}

TEST(Batch, EveryFrameOnceAndNeverMoreThanMaxInFlight) {
  constexpr std::size_t kFrames = 40;
  for (std::size_t max_in_flight : {1u, 2u, 3u}) {
    std::atomic<int> alive{0}, most_alive{0};
    std::vector<int> written(kFrames, 0);
    cli::run_batch<int, int>(
        kFrames, {max_in_flight},
        [&](std::size_t i) {
          const int now = ++alive;
          int seen = most_alive.load();
          while (now > seen && !most_alive.compare_exchange_weak(seen, now)) {
          }
          return static_cast<int>(i) * 10;
        },
        [&](std::size_t, int& input) {
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          return input + 1;
        },
        [&](std::size_t i, int& result) {
          EXPECT_EQ(result, static_cast<int>(i) * 10 + 1);
          ++written[i];
          --alive;
        });
    for (std::size_t i = 0; i < kFrames; ++i)
      EXPECT_EQ(written[i], 1) << "frame " << i;
    EXPECT_LE(most_alive.load(), static_cast<int>(max_in_flight));
    EXPECT_GE(most_alive.load(), 1);
  }
}

TEST(Batch, FirstFailureStopsTheBatchAndPropagates) {
  std::atomic<int> written{0};
  EXPECT_THROW((cli::run_batch<int, int>(
                   100, {2}, [](std::size_t i) { return static_cast<int>(i); },
                   [](std::size_t i, int& v) {
                     if (i == 10) throw RunError("frame 10 failed");
                     return v;
                   },
                   [&](std::size_t, int&) { ++written; })),
               RunError);
  EXPECT_LT(written.load(), 100);
}

// Runs Progress in a child whose stderr is a pseudo-terminal (use_pty) or a pipe, and returns
// everything the child wrote to stderr.
std::string progress_output(bool use_pty, bool quiet) {
  int fds[2] = {-1, -1};
  int master = -1;
  pid_t child;
  if (use_pty) {
    child = forkpty(&master, nullptr, nullptr, nullptr);
  } else {
    if (pipe(fds) != 0) return "pipe failed";
    child = fork();
  }
  if (child == 0) {
    if (!use_pty) {
      dup2(fds[1], STDERR_FILENO);
      close(fds[0]);
    }
    {
      cli::Progress progress("frames", 3, quiet);
      for (int i = 0; i < 3; ++i) {
        progress.phase("meshing frame " + std::to_string(i));
        progress.advance();
      }
      progress.finish("3 meshes");
    }
    _exit(0);
  }
  const int fd = use_pty ? master : fds[0];
  if (!use_pty) close(fds[1]);
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n <= 0) break; // EOF (pipe) or EIO once the pty's child has exited
    text.append(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  int status = 0;
  waitpid(child, &status, 0);
  return text;
}

TEST(Progress, RedrawnLineOnATerminalOneSummaryLineInAPipe) {
  const std::string terminal = progress_output(/*use_pty=*/true, /*quiet=*/false);
  EXPECT_NE(terminal.find('\r'), std::string::npos) << terminal;
  EXPECT_NE(terminal.find("3/3"), std::string::npos) << terminal;
  EXPECT_NE(terminal.find("ETA"), std::string::npos) << terminal;

  const std::string piped = progress_output(/*use_pty=*/false, /*quiet=*/false);
  EXPECT_EQ(piped.find('\r'), std::string::npos) << piped;
  EXPECT_EQ(piped.find("ETA"), std::string::npos) << piped;
  EXPECT_EQ(std::count(piped.begin(), piped.end(), '\n'), 1) << piped;
  EXPECT_NE(piped.find("frames: 3/3 done"), std::string::npos) << piped;
  EXPECT_NE(piped.find("3 meshes"), std::string::npos) << piped;

  EXPECT_EQ(progress_output(/*use_pty=*/true, /*quiet=*/true), "");
  EXPECT_EQ(progress_output(/*use_pty=*/false, /*quiet=*/true), "");
}

} // namespace
} // namespace tait
