// Where a process stands in a data-parallel job, read from the environment that torchrun
// (MASTER_ADDR, MASTER_PORT, RANK, WORLD_SIZE, LOCAL_RANK), `skyear launch` (the same) or
// Slurm (SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID, SLURM_NODELIST) sets, and the options of
// the c10d/Gloo connection. Free of LibTorch, so the launcher and its tests stay light.
#pragma once

#include <functional>
#include <string>

namespace skyear {

struct DistributedOptions {
  // Bound on the rendezvous and on every collective: a peer that is alive but stuck (or a
  // machine that vanished without closing its sockets) makes the others fail after this
  // long. A killed process closes its sockets, which the others notice at once.
  double timeout_s = 300;
  // Gradients are all-reduced in buckets of about this many MiB (PyTorch DDP's default).
  double bucket_mb = 25;

  template <class V>
  void Visit(V& v) {
    v("timeout_s", timeout_s);
    v("bucket_mb", bucket_mb);
  }
  void Validate() const;
};

struct DistributedEnv {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr;  // host of rank 0, which runs the rendezvous store
  int master_port = 29500;  // torchrun's default
  std::string socket_ifname;  // GLOO_SOCKET_IFNAME: network interface(s) for Gloo, comma-separated; empty: by hostname
  std::string source;       // "torchrun" or "slurm": which variables were read
  // TORCHELASTIC_USE_AGENT_STORE=True: torchrun's agent already hosts the store at
  // MASTER_ADDR:MASTER_PORT, so every rank is a client, under the prefix
  // /worker/attempt_<TORCHELASTIC_RESTART_COUNT> (as torch.distributed does).
  bool agent_store = false;
  std::string store_prefix;

  // "rank 1 of 4 (local rank 1), store 10.0.0.1:29500, from the torchrun-style environment"
  std::string Describe() const;
};

// Returns the variable's value or null (std::getenv by default; tests pass a map).
using EnvLookup = std::function<const char*(const char*)>;

// torchrun's variables win over Slurm's; MASTER_ADDR and MASTER_PORT may come with either
// (under Slurm, MASTER_ADDR defaults to the first host of SLURM_NODELIST). Throws ConfigError
// naming the variable that is missing or malformed.
DistributedEnv ReadDistributedEnv(const EnvLookup& lookup = {});

// The first host of a Slurm node list: "node[03-05,09],gpu1" -> "node03". Throws ConfigError
// on an empty or malformed list.
std::string FirstHostOfNodeList(const std::string& nodelist);

}  // namespace skyear
