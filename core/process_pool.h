// Child processes of this program, a bounded number at a time: `skyear launch` runs its
// ranks through it (all at once, the first failure stopping the rest) and `skyear sweep
// --jobs N` its training runs (N at a time, failures collected). Children are started with
// fork + execve (no shell: arguments go as a vector), die with their parent
// (PR_SET_PDEATHSIG), and SIGINT/SIGTERM/SIGHUP sent to this process are forwarded to them;
// signals are taken synchronously with sigtimedwait, so forwarding and reaping happen in one
// loop without handlers.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace skyear {

struct ChildProcess {
  std::string label;               // for messages: "rank 1", "run 7"
  std::string program;             // path passed to execve
  std::vector<std::string> argv;   // argv[0] included
  std::optional<std::vector<std::string>> env;  // KEY=VALUE; none: this process's environment
};

struct ProcessPoolOptions {
  int max_running = 1;              // children alive at once
  bool stop_on_failure = false;     // the first failure stops the others and starts no more
  double grace_s = 10;              // SIGTERM -> SIGKILL delay when stopping children
  void Validate() const;
};

struct ChildOutcome {
  std::string label;
  pid_t pid = -1;        // -1: never started
  bool ok = false;       // exited with code 0
  std::string how;       // "exited with code 3", "was killed by signal 9 (Killed)"
};

struct ProcessPoolResult {
  std::vector<ChildOutcome> outcomes;  // in the order of the children given
  int interrupted_by = 0;              // the signal that interrupted the pool, 0 if none
  std::optional<size_t> first_failure; // index of the first child that failed (not counting interrupts)
  bool all_ok() const;
};

// Runs every child, at most max_running at a time, and waits for all of them. Throws Error
// only when a child cannot be started (fork fails; the running ones are killed first); an
// exec failure is the child's exit code 127.
ProcessPoolResult RunProcessPool(const std::vector<ChildProcess>& children, const ProcessPoolOptions& options);

// "exited with code N" / "was killed by signal N (name)" for a waitpid status.
std::string DescribeExitStatus(int status);

}  // namespace skyear
