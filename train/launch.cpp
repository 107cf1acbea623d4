// The local launcher (see launch.h): the ranks are children of one process pool
// (core/process_pool.h), all started at once; the first that fails stops the others.
#include "train/launch.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "core/process_pool.h"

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

  std::vector<std::string> argv = {program};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<ChildProcess> ranks;
  for (int rank = 0; rank < options.nproc; ++rank) {
    std::vector<std::string> env = base;
    env.push_back("RANK=" + std::to_string(rank));
    env.push_back("LOCAL_RANK=" + std::to_string(rank));
    ranks.push_back({"rank " + std::to_string(rank), program, argv, env});
  }
  ProcessPoolOptions pool;
  pool.max_running = options.nproc;
  pool.stop_on_failure = true;
  pool.grace_s = options.grace_s;
  const ProcessPoolResult r = RunProcessPool(ranks, pool);
  if (r.interrupted_by)
    throw Error(std::string("launch: interrupted by ") + ::strsignal(r.interrupted_by) +
                "; the signal was forwarded to every rank");
  if (r.first_failure) {
    const ChildOutcome& o = r.outcomes[*r.first_failure];
    throw Error("launch: " + o.label + " of " + std::to_string(options.nproc) + " (pid " + std::to_string(o.pid) + ") " +
                o.how + "; the other ranks were stopped");
  }
}

}  // namespace skyear
