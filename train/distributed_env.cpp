// Reading the torchrun / Slurm environment (see distributed_env.h).
#include "train/distributed_env.h"

#include <cerrno>
#include <cstdlib>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void DistributedOptions::Validate() const {
  RequirePositive(timeout_s, "--dist-timeout");
  RequirePositive(bucket_mb, "--dist-bucket-mb");
}

std::string DistributedEnv::Describe() const {
  return "rank " + std::to_string(rank) + " of " + std::to_string(world_size) + " (local rank " +
         std::to_string(local_rank) + "), store " + master_addr + ":" + std::to_string(master_port) + ", from the " +
         source + "-style environment";
}

namespace {

const char* Get(const EnvLookup& lookup, const char* name) {
  const char* v = lookup ? lookup(name) : std::getenv(name);
  return v && *v ? v : nullptr;
}

long ParseInt(const char* value, const char* name, long min, long max) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(value, &end, 10);
  if (errno != 0 || end == value || *end != '\0' || v < min || v > max)
    throw ConfigError(std::string(name) + "='" + value + "': expected an integer in [" + std::to_string(min) + ", " +
                      std::to_string(max) + "]");
  return v;
}

}  // namespace

std::string FirstHostOfNodeList(const std::string& nodelist) {
  // Grammar (Slurm's hostlist): host[,host...], host = prefix[ranges]suffix, ranges = a[-b][,c...].
  const size_t bracket = nodelist.find('['), comma = nodelist.find(',');
  if (nodelist.empty() || nodelist[0] == ',' || nodelist[0] == '[')
    throw ConfigError("SLURM_NODELIST='" + nodelist + "': expected a node list such as node[01-04]");
  if (bracket == std::string::npos || (comma != std::string::npos && comma < bracket))
    return nodelist.substr(0, comma);
  const size_t close = nodelist.find(']', bracket);
  const size_t first_end = nodelist.find_first_of(",-]", bracket + 1);
  if (close == std::string::npos || first_end == bracket + 1)
    throw ConfigError("SLURM_NODELIST='" + nodelist + "': unbalanced or empty [ ] range");
  std::string suffix;
  for (size_t i = close + 1; i < nodelist.size() && nodelist[i] != ','; ++i) suffix += nodelist[i];
  return nodelist.substr(0, bracket) + nodelist.substr(bracket + 1, first_end - bracket - 1) + suffix;
}

DistributedEnv ReadDistributedEnv(const EnvLookup& lookup) {
  DistributedEnv env;
  const char* rank = Get(lookup, "RANK");
  const char* world = Get(lookup, "WORLD_SIZE");
  if (rank || world) {
    if (!rank || !world) throw ConfigError("--distributed: RANK and WORLD_SIZE must be set together (torchrun sets both)");
    env.source = "torchrun";
    env.world_size = static_cast<int>(ParseInt(world, "WORLD_SIZE", 1, 1 << 20));
    env.rank = static_cast<int>(ParseInt(rank, "RANK", 0, env.world_size - 1));
    const char* local = Get(lookup, "LOCAL_RANK");
    env.local_rank = local ? static_cast<int>(ParseInt(local, "LOCAL_RANK", 0, env.world_size - 1)) : env.rank;
  } else if (const char* procid = Get(lookup, "SLURM_PROCID")) {
    const char* ntasks = Get(lookup, "SLURM_NTASKS");
    if (!ntasks) throw ConfigError("--distributed: SLURM_PROCID is set but SLURM_NTASKS is not (run under srun)");
    env.source = "slurm";
    env.world_size = static_cast<int>(ParseInt(ntasks, "SLURM_NTASKS", 1, 1 << 20));
    env.rank = static_cast<int>(ParseInt(procid, "SLURM_PROCID", 0, env.world_size - 1));
    const char* local = Get(lookup, "SLURM_LOCALID");
    env.local_rank = local ? static_cast<int>(ParseInt(local, "SLURM_LOCALID", 0, env.world_size - 1)) : 0;
  } else {
    throw ConfigError(
        "--distributed: no RANK/WORLD_SIZE (torchrun, skyear launch) or SLURM_PROCID/SLURM_NTASKS (srun) in the "
        "environment; start the processes with `skyear launch --nproc N -- train ...`, torchrun or srun");
  }
  if (const char* addr = Get(lookup, "MASTER_ADDR")) {
    env.master_addr = addr;
  } else if (env.source == "slurm" && Get(lookup, "SLURM_NODELIST")) {
    env.master_addr = FirstHostOfNodeList(Get(lookup, "SLURM_NODELIST"));
  } else {
    throw ConfigError("--distributed: MASTER_ADDR (the host of rank 0) is not set" +
                      std::string(env.source == "slurm" ? " and neither is SLURM_NODELIST" : ""));
  }
  if (const char* port = Get(lookup, "MASTER_PORT")) env.master_port = static_cast<int>(ParseInt(port, "MASTER_PORT", 1, 65535));
  if (const char* ifname = Get(lookup, "GLOO_SOCKET_IFNAME")) env.socket_ifname = ifname;
  const char* agent = Get(lookup, "TORCHELASTIC_USE_AGENT_STORE");
  if (agent && std::string(agent) == "True") {
    env.agent_store = true;
    const char* attempt = Get(lookup, "TORCHELASTIC_RESTART_COUNT");
    env.store_prefix = std::string("/worker/attempt_") + (attempt ? attempt : "0");
  }
  return env;
}

}  // namespace skyear
