// The local launcher (see launch.h): fork + exec of N ranks, signals taken synchronously
// with sigtimedwait so forwarding and reaping happen in one loop without handlers.
#include "train/launch.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <optional>

#include "core/error.h"

extern char** environ;

namespace skyear {

void LaunchOptions::Validate() const {
  if (nproc < 1) throw ConfigError("--nproc: expected >= 1, got " + std::to_string(nproc));
  if (master_addr.empty()) throw ConfigError("--master-addr: expected the host of rank 0");
  if (master_port < 0 || master_port > 65535)
    throw ConfigError("--master-port: expected 0 (a free port) .. 65535, got " + std::to_string(master_port));
  if (!(grace_s >= 0)) throw ConfigError("--grace: expected >= 0 seconds");
}

int FreePort(const std::string& addr) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw Error("launch: cannot open a socket to find a free port: " + std::string(std::strerror(errno)));
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = 0;
  if (addr == "localhost" || ::inet_pton(AF_INET, addr.c_str(), &sa.sin_addr) != 1) sa.sin_addr.s_addr = htonl(INADDR_ANY);
  if (addr == "localhost") sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof sa;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw Error("launch: cannot find a free port on " + addr + ": " + why);
  }
  ::close(fd);
  return ntohs(sa.sin_port);
}

namespace {
using Clock = std::chrono::steady_clock;

std::string HowItEnded(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + ::strsignal(WTERMSIG(status)) + ")";
  return "ended with status " + std::to_string(status);
}

// Restores the caller's signal mask however Launch leaves.
class SignalMask {
 public:
  explicit SignalMask(const sigset_t& block) { ::sigprocmask(SIG_BLOCK, &block, &old_); }
  ~SignalMask() { ::sigprocmask(SIG_SETMASK, &old_, nullptr); }
  const sigset_t& old() const { return old_; }

 private:
  sigset_t old_;
};

bool IsLoopback(const std::string& addr) { return addr == "localhost" || addr.rfind("127.", 0) == 0 || addr == "::1"; }
}  // namespace

void Launch(const LaunchOptions& options, const std::string& program, const std::vector<std::string>& args) {
  options.Validate();
  const int port = options.master_port > 0 ? options.master_port : FreePort(options.master_addr);
  spdlog::info("launch: {} processes of {}, store {}:{}", options.nproc, program, options.master_addr, port);

  // The environment every rank shares; the variables set here replace inherited ones.
  const std::vector<std::string> ours = {"MASTER_ADDR", "MASTER_PORT", "RANK", "WORLD_SIZE", "LOCAL_RANK",
                                         "LOCAL_WORLD_SIZE"};
  std::vector<std::string> base;
  bool has_ifname = false;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    const std::string key = kv.substr(0, kv.find('='));
    if (key == "GLOO_SOCKET_IFNAME") has_ifname = true;
    if (std::find(ours.begin(), ours.end(), key) == ours.end()) base.push_back(kv);
  }
  base.push_back("MASTER_ADDR=" + options.master_addr);
  base.push_back("MASTER_PORT=" + std::to_string(port));
  base.push_back("WORLD_SIZE=" + std::to_string(options.nproc));
  base.push_back("LOCAL_WORLD_SIZE=" + std::to_string(options.nproc));
  if (!has_ifname && IsLoopback(options.master_addr)) base.push_back("GLOO_SOCKET_IFNAME=lo");

  sigset_t watched;
  sigemptyset(&watched);
  for (int s : {SIGCHLD, SIGINT, SIGTERM, SIGHUP}) sigaddset(&watched, s);
  const SignalMask mask(watched);  // taken with sigtimedwait below, and unblocked in the children

  std::vector<std::string> argv_strings = {program};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::map<pid_t, int> alive;  // pid -> rank
  const pid_t self = ::getpid();
  auto signal_all = [&](int sig) {
    for (const auto& [pid, rank] : alive) ::kill(pid, sig);
  };
  for (int rank = 0; rank < options.nproc; ++rank) {
    std::vector<std::string> env = base;
    env.push_back("RANK=" + std::to_string(rank));
    env.push_back("LOCAL_RANK=" + std::to_string(rank));
    std::vector<char*> envp;
    for (auto& kv : env) envp.push_back(kv.data());
    envp.push_back(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
      signal_all(SIGKILL);
      throw Error("launch: cannot start rank " + std::to_string(rank) + ": " + std::strerror(errno));
    }
    if (pid == 0) {
      // Only async-signal-safe calls between fork and exec. A child outlives no launcher.
      ::sigprocmask(SIG_SETMASK, &mask.old(), nullptr);
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != self) ::_exit(126);
      ::execve(program.c_str(), argv.data(), envp.data());
      const char msg[] = "skyear launch: exec failed\n";
      [[maybe_unused]] const auto n = ::write(2, msg, sizeof msg - 1);
      ::_exit(127);
    }
    alive[pid] = rank;
    spdlog::info("launch: rank {} pid {}", rank, pid);
  }

  struct Failure {
    int rank;
    pid_t pid;
    std::string how;
  };
  std::optional<Failure> failure;
  int interrupted = 0;
  std::optional<Clock::time_point> kill_at;  // SIGKILL whoever is left then
  while (!alive.empty()) {
    timespec tick{0, 200 * 1000 * 1000};
    siginfo_t info;
    const int sig = ::sigtimedwait(&watched, &info, &tick);
    if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP) {
      if (!interrupted) {
        interrupted = sig;
        spdlog::warn("launch: {}: forwarding it to the {} running rank(s)", ::strsignal(sig), alive.size());
        signal_all(sig);
        kill_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.grace_s));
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
      const int rank = it->second;
      const pid_t pid = it->first;
      it = alive.erase(it);
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        spdlog::debug("launch: rank {} finished", rank);
        continue;
      }
      if (failure || interrupted) continue;
      failure = Failure{rank, pid, HowItEnded(status)};
      spdlog::error("launch: rank {} (pid {}) {}; stopping the {} running rank(s)", rank, pid, failure->how, alive.size());
      signal_all(SIGTERM);
      kill_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.grace_s));
    }
    if (kill_at && Clock::now() >= *kill_at && !alive.empty()) {
      spdlog::warn("launch: {} ranks still running {} s after SIGTERM: SIGKILL", alive.size(), options.grace_s);
      signal_all(SIGKILL);
      kill_at.reset();
    }
  }
  if (interrupted)
    throw Error(std::string("launch: interrupted by ") + ::strsignal(interrupted) + "; the signal was forwarded to every rank");
  if (failure)
    throw Error("launch: rank " + std::to_string(failure->rank) + " of " + std::to_string(options.nproc) + " (pid " +
                std::to_string(failure->pid) + ") " + failure->how + "; the other ranks were stopped");
}

}  // namespace skyear
