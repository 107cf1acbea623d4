// Bounded pool of child processes (see process_pool.h).
#include "core/process_pool.h"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <map>

#include "core/error.h"

extern char** environ;

namespace skyear {
namespace {
using Clock = std::chrono::steady_clock;

// Restores the caller's signal mask however the pool leaves.
class SignalMask {
 public:
  explicit SignalMask(const sigset_t& block) { ::sigprocmask(SIG_BLOCK, &block, &old_); }
  ~SignalMask() { ::sigprocmask(SIG_SETMASK, &old_, nullptr); }
  const sigset_t& old() const { return old_; }

 private:
  sigset_t old_;
};

std::vector<char*> CStrings(std::vector<std::string>& strings) {
  std::vector<char*> out;
  for (auto& s : strings) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

Clock::time_point After(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}
}  // namespace

void ProcessPoolOptions::Validate() const {
  if (max_running < 1) throw ConfigError("process pool: expected at least 1 child at a time, got " + std::to_string(max_running));
  if (!(grace_s >= 0)) throw ConfigError("process pool: expected a grace period >= 0 seconds");
}

bool ProcessPoolResult::all_ok() const {
  if (interrupted_by) return false;
  for (const auto& o : outcomes)
    if (!o.ok) return false;
  return true;
}

std::string DescribeExitStatus(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + ::strsignal(WTERMSIG(status)) + ")";
  return "ended with status " + std::to_string(status);
}

ProcessPoolResult RunProcessPool(const std::vector<ChildProcess>& children, const ProcessPoolOptions& options) {
  options.Validate();
  ProcessPoolResult result;
  for (const auto& c : children) result.outcomes.push_back({c.label, -1, false, "was not started"});

  sigset_t watched;
  sigemptyset(&watched);
  for (int s : {SIGCHLD, SIGINT, SIGTERM, SIGHUP}) sigaddset(&watched, s);
  const SignalMask mask(watched);  // taken with sigtimedwait below, and unblocked in the children

  std::map<pid_t, size_t> alive;  // pid -> child index
  const pid_t self = ::getpid();
  auto signal_all = [&](int sig) {
    for (const auto& [pid, index] : alive) ::kill(pid, sig);
  };
  size_t next = 0;
  bool stopping = false;  // no more starts: a failure with stop_on_failure, or an interrupt
  std::optional<Clock::time_point> kill_at;  // SIGKILL whoever is left then

  auto start_more = [&] {
    while (!stopping && next < children.size() && static_cast<int>(alive.size()) < options.max_running) {
      const size_t index = next++;
      const ChildProcess& c = children[index];
      std::vector<std::string> argv_strings = c.argv;
      std::vector<std::string> env_strings;
      if (c.env) {
        env_strings = *c.env;
      } else {
        for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
      }
      std::vector<char*> argv = CStrings(argv_strings), envp = CStrings(env_strings);
      const pid_t pid = ::fork();
      if (pid < 0) {
        const std::string why = std::strerror(errno);
        signal_all(SIGKILL);
        for (const auto& [p, i] : alive) ::waitpid(p, nullptr, 0);
        throw Error("cannot start " + c.label + " (" + c.program + "): " + why);
      }
      if (pid == 0) {
        // Only async-signal-safe calls between fork and exec. A child outlives no parent.
        ::sigprocmask(SIG_SETMASK, &mask.old(), nullptr);
        ::prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (::getppid() != self) ::_exit(126);
        ::execve(c.program.c_str(), argv.data(), envp.data());
        const char msg[] = "skyear: exec failed\n";
        [[maybe_unused]] const auto n = ::write(2, msg, sizeof msg - 1);
        ::_exit(127);
      }
      alive[pid] = index;
      result.outcomes[index].pid = pid;
      result.outcomes[index].how = "running";
      spdlog::debug("process pool: {} started, pid {}", c.label, pid);
    }
  };

  start_more();
  while (!alive.empty()) {
    timespec tick{0, 200 * 1000 * 1000};
    siginfo_t info;
    const int sig = ::sigtimedwait(&watched, &info, &tick);
    if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP) {
      if (!result.interrupted_by) {
        result.interrupted_by = sig;
        stopping = true;
        spdlog::warn("{}: forwarding it to the {} running child process(es)", ::strsignal(sig), alive.size());
        signal_all(sig);
        kill_at = After(options.grace_s);
      } else {
        signal_all(SIGKILL);  // a second interrupt: no more patience
      }
    }
    for (auto it = alive.begin(); it != alive.end();) {
      int status = 0;
      if (::waitpid(it->first, &status, WNOHANG) != it->first) {
        ++it;
        continue;
      }
      const size_t index = it->second;
      const pid_t pid = it->first;
      it = alive.erase(it);
      ChildOutcome& o = result.outcomes[index];
      o.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      o.how = DescribeExitStatus(status);
      if (o.ok) {
        spdlog::debug("process pool: {} finished", o.label);
        continue;
      }
      if (result.interrupted_by) continue;
      if (!result.first_failure) result.first_failure = index;
      if (options.stop_on_failure && !stopping) {
        stopping = true;
        spdlog::error("{} (pid {}) {}; stopping the {} running child process(es)", o.label, pid, o.how, alive.size());
        signal_all(SIGTERM);
        kill_at = After(options.grace_s);
      } else {
        spdlog::error("{} (pid {}) {}", o.label, pid, o.how);
      }
    }
    if (kill_at && Clock::now() >= *kill_at && !alive.empty()) {
      spdlog::warn("{} child process(es) still running {} s after SIGTERM: SIGKILL", alive.size(), options.grace_s);
      signal_all(SIGKILL);
      kill_at.reset();
    }
    start_more();
  }
  return result;
}

}  // namespace skyear
