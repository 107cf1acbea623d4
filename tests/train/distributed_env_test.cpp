// Tests for train/distributed_env: the torchrun and Slurm variables, which wins, Slurm node
// lists, and errors that name the variable.
#include "train/distributed_env.h"

#include <gtest/gtest.h>

#include <map>

#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

EnvLookup From(const std::map<std::string, std::string>& vars) {
  return [vars](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

TEST(DistributedEnvTest, TorchrunVariables) {
  const auto env = ReadDistributedEnv(From({{"MASTER_ADDR", "10.1.2.3"}, {"MASTER_PORT", "29555"}, {"RANK", "3"},
                                            {"WORLD_SIZE", "4"}, {"LOCAL_RANK", "1"}, {"GLOO_SOCKET_IFNAME", "eth0"}}));
  EXPECT_EQ(env.rank, 3);
  EXPECT_EQ(env.world_size, 4);
  EXPECT_EQ(env.local_rank, 1);
  EXPECT_EQ(env.master_addr, "10.1.2.3");
  EXPECT_EQ(env.master_port, 29555);
  EXPECT_EQ(env.socket_ifname, "eth0");
  EXPECT_EQ(env.source, "torchrun");
  EXPECT_EQ(env.Describe(), "rank 3 of 4 (local rank 1), store 10.1.2.3:29555, from the torchrun-style environment");
  EXPECT_FALSE(env.agent_store);
}

TEST(DistributedEnvTest, TorchrunAgentStore) {
  const auto env = ReadDistributedEnv(From({{"MASTER_ADDR", "h"}, {"RANK", "0"}, {"WORLD_SIZE", "2"},
                                            {"TORCHELASTIC_USE_AGENT_STORE", "True"}, {"TORCHELASTIC_RESTART_COUNT", "2"}}));
  EXPECT_TRUE(env.agent_store);  // torchrun's agent hosts the store: rank 0 must not
  EXPECT_EQ(env.store_prefix, "/worker/attempt_2");
}

TEST(DistributedEnvTest, SlurmVariablesAndTorchrunWins) {
  const std::map<std::string, std::string> slurm = {{"SLURM_PROCID", "5"}, {"SLURM_NTASKS", "8"}, {"SLURM_LOCALID", "1"},
                                                    {"SLURM_NODELIST", "gpu[07-08]"}};
  auto env = ReadDistributedEnv(From(slurm));
  EXPECT_EQ(env.source, "slurm");
  EXPECT_EQ(env.rank, 5);
  EXPECT_EQ(env.world_size, 8);
  EXPECT_EQ(env.local_rank, 1);
  EXPECT_EQ(env.master_addr, "gpu07");  // the first node hosts rank 0 under srun's block distribution
  EXPECT_EQ(env.master_port, 29500);
  auto both = slurm;
  both.insert({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "127.0.0.1"}});
  env = ReadDistributedEnv(From(both));
  EXPECT_EQ(env.source, "torchrun");
  EXPECT_EQ(env.rank, 0);
  EXPECT_EQ(env.world_size, 2);
  EXPECT_EQ(env.local_rank, 0);  // LOCAL_RANK absent: the rank
  EXPECT_EQ(env.master_addr, "127.0.0.1");
}

TEST(DistributedEnvTest, SlurmNodeLists) {
  EXPECT_EQ(FirstHostOfNodeList("node17"), "node17");
  EXPECT_EQ(FirstHostOfNodeList("a1,b2"), "a1");
  EXPECT_EQ(FirstHostOfNodeList("node[03-05,09],gpu1"), "node03");
  EXPECT_EQ(FirstHostOfNodeList("node[7,9]"), "node7");
  EXPECT_EQ(FirstHostOfNodeList("rack1-[002-004]-ib"), "rack1-002-ib");
  EXPECT_EQ(FirstHostOfNodeList("login,node[1-2]"), "login");
  test::ExpectThrowNaming<ConfigError>([] { FirstHostOfNodeList(""); }, "SLURM_NODELIST=''");
  test::ExpectThrowNaming<ConfigError>([] { FirstHostOfNodeList("node[1-2"); }, "unbalanced");
}

TEST(DistributedEnvTest, MissingOrMalformedVariablesNameTheVariable) {
  test::ExpectThrowNaming<ConfigError>([] { ReadDistributedEnv(From({})); }, "skyear launch --nproc N");
  test::ExpectThrowNaming<ConfigError>([] { ReadDistributedEnv(From({{"RANK", "0"}})); },
                                       "RANK and WORLD_SIZE must be set together");
  test::ExpectThrowNaming<ConfigError>(
      [] { ReadDistributedEnv(From({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}})); },
      "RANK='2': expected an integer in [0, 1]");
  test::ExpectThrowNaming<ConfigError>(
      [] { ReadDistributedEnv(From({{"RANK", "0"}, {"WORLD_SIZE", "two"}, {"MASTER_ADDR", "h"}})); }, "WORLD_SIZE='two'");
  test::ExpectThrowNaming<ConfigError>([] { ReadDistributedEnv(From({{"RANK", "0"}, {"WORLD_SIZE", "2"}})); },
                                       "MASTER_ADDR (the host of rank 0) is not set");
  test::ExpectThrowNaming<ConfigError>(
      [] { ReadDistributedEnv(From({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "70000"}})); },
      "MASTER_PORT='70000'");
  test::ExpectThrowNaming<ConfigError>([] { ReadDistributedEnv(From({{"SLURM_PROCID", "0"}})); }, "SLURM_NTASKS");
  test::ExpectThrowNaming<ConfigError>([] { ReadDistributedEnv(From({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}})); },
                                       "neither is SLURM_NODELIST");
}

TEST(DistributedEnvTest, OptionsValidate) {
  DistributedOptions o;
  EXPECT_NO_THROW(o.Validate());
  EXPECT_DOUBLE_EQ(o.timeout_s, 300);
  EXPECT_DOUBLE_EQ(o.bucket_mb, 25);
  o.timeout_s = 0;
  test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, "--dist-timeout");
  o.timeout_s = 1;
  o.bucket_mb = -1;
  test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, "--dist-bucket-mb");
}

}  // namespace
}  // namespace skyear
