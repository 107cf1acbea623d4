// `skyear launch`: starts N local copies of a program with the environment torchrun gives
// its workers (MASTER_ADDR, MASTER_PORT, RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE),
// forwards SIGINT/SIGTERM/SIGHUP to them, and on the first child that fails stops the others
// (SIGTERM, then SIGKILL after a grace period) and reports it.
#pragma once

#include <string>
#include <vector>

namespace skyear {

struct LaunchOptions {
  int nproc = 1;
  std::string master_addr = "127.0.0.1";  // local processes: loopback
  int master_port = 0;                    // 0: a free port chosen by the system
  double grace_s = 10;                    // SIGTERM -> SIGKILL delay when stopping children

  template <class V>
  void Visit(V& v) {
    v("nproc", nproc);
    v("master_addr", master_addr);
    v("master_port", master_port);
    v("grace_s", grace_s);
  }
  void Validate() const;
};

// Runs `program` with `args` as ranks 0..nproc-1 and waits for all of them. The children's
// stdout and stderr are this process's. On a loopback master_addr, GLOO_SOCKET_IFNAME
// defaults to "lo". Returns when every child exited 0; otherwise throws Error naming the
// first rank that failed and how (exit code or signal), or the signal that interrupted the
// launch.
void Launch(const LaunchOptions& options, const std::string& program, const std::vector<std::string>& args);

// A TCP port on `addr` that is free now (bind to port 0, read it, close).
int FreePort(const std::string& addr);

}  // namespace skyear
