// c10d TCPStore + ProcessGroupGloo behind the trainer's Communicator (see distributed.h).
#include "train/distributed.h"

// Debian's libtorch is built with Gloo, but its header hides the class unless this is set
// (TorchConfig's compile flags set it; the file does not rely on that).
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO
#endif
#include <spdlog/spdlog.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <csignal>
#include <functional>
#include <map>
#include <thread>

namespace skyear {

namespace {
using Clock = std::chrono::steady_clock;

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

std::string FailedKey(int rank) { return "skyear/failed/" + std::to_string(rank); }

std::string Truncated(std::string s) {
  // Gloo's messages carry a source location and sometimes a C++ backtrace; keep the gist.
  const size_t bt = s.find("\nException raised from");
  if (bt != std::string::npos) s.resize(bt);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}
}  // namespace

struct Communicator::Impl {
  DistributedEnv env;
  DistributedOptions options;
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;

  std::string Where() const { return "rank " + std::to_string(env.rank) + " of " + std::to_string(env.world_size); }

  // Which peers went away? Every rank that sees a collective fail posts a key in the store
  // (hosted by rank 0); the ranks that do not post one within a few seconds are named.
  std::string Diagnose() const {
    try {
      store->setTimeout(std::chrono::seconds(5));
      store->set(FailedKey(env.rank), Bytes("1"));
      std::string silent;
      const auto deadline = Clock::now() + std::chrono::seconds(3);
      do {
        silent.clear();
        for (int r = 0; r < env.world_size; ++r)
          if (r != env.rank && !store->check({FailedKey(r)})) silent += (silent.empty() ? "" : ", ") + std::to_string(r);
        if (silent.empty()) return "every other rank saw the failure too";
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      } while (Clock::now() < deadline);
      return "rank " + silent + " stopped, was killed or is stuck (it did not report the failure)";
    } catch (const std::exception&) {
      return "rank 0 stopped or was killed (its rendezvous store at " + env.master_addr + ":" +
             std::to_string(env.master_port) + " is unreachable)";
    }
  }

  [[noreturn]] void Fail(const std::string& what, const std::exception& e) const {
    const std::string cause = Truncated(e.what());
    throw DistributedError(Where() + ": " + what + " failed: " + Diagnose() + " [" + cause + "]; timeout " +
                           std::to_string(static_cast<int>(options.timeout_s)) + " s (--dist-timeout)");
  }

  // Runs `op` on each bucket of same-dtype tensors (flattened when there are several) and
  // copies the results back.
  void Bucketed(const std::vector<torch::Tensor>& tensors, const std::string& what,
                const std::function<c10::intrusive_ptr<c10d::Work>(std::vector<at::Tensor>&)>& op) {
    torch::NoGradGuard no_grad;  // in-place writes into parameters that require grad
    const auto cap = static_cast<int64_t>(options.bucket_mb * 1024 * 1024);
    std::vector<std::vector<torch::Tensor>> buckets;
    std::map<c10::ScalarType, size_t> open;  // dtype -> index of its bucket being filled
    std::map<c10::ScalarType, int64_t> open_bytes;
    for (const auto& t : tensors) {
      const auto dtype = t.scalar_type();
      const int64_t bytes = t.numel() * static_cast<int64_t>(t.element_size());
      auto it = open.find(dtype);
      if (it == open.end() || open_bytes[dtype] + bytes > cap) {
        open[dtype] = buckets.size();
        open_bytes[dtype] = 0;
        buckets.emplace_back();
      }
      buckets[open[dtype]].push_back(t);
      open_bytes[dtype] += bytes;
    }
    std::vector<std::vector<at::Tensor>> flats(buckets.size());
    std::vector<c10::intrusive_ptr<c10d::Work>> works;
    try {
      for (size_t i = 0; i < buckets.size(); ++i) {
        const auto& b = buckets[i];
        if (b.size() == 1 && b[0].is_contiguous()) {
          flats[i] = {b[0]};
        } else {
          std::vector<torch::Tensor> parts;
          for (const auto& t : b) parts.push_back(t.reshape({-1}));
          flats[i] = {torch::cat(parts)};
        }
        works.push_back(op(flats[i]));
      }
    } catch (const std::exception& e) {
      Fail(what, e);
    }
    std::exception_ptr first;
    for (auto& w : works) {
      try {
        w->wait();
      } catch (const std::exception&) {
        if (!first) first = std::current_exception();  // still wait for the others: they use our tensors
      }
    }
    if (first) {
      try {
        std::rethrow_exception(first);
      } catch (const std::exception& e) {
        Fail(what, e);
      }
    }
    for (size_t i = 0; i < buckets.size(); ++i) {
      const auto& b = buckets[i];
      if (b.size() == 1 && flats[i][0].is_same(b[0])) continue;
      int64_t offset = 0;
      for (const auto& t : b) {
        t.copy_(flats[i][0].narrow(0, offset, t.numel()).view(t.sizes()));
        offset += t.numel();
      }
    }
  }
};

Communicator::Communicator(const DistributedEnv& env, const DistributedOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Validate();
  impl_->env = env;
  impl_->options = options;
  // A peer that dies leaves half-closed sockets; a write to one must be an error the
  // collective reports, not a SIGPIPE that kills this process without a word.
  std::signal(SIGPIPE, SIG_IGN);
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(options.timeout_s * 1000));
  const std::string store_addr = env.master_addr + ":" + std::to_string(env.master_port);
  spdlog::info("distributed: {}: connecting (Gloo, timeout {} s)", env.Describe(), options.timeout_s);
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(env.master_port);
    so.isServer = env.rank == 0 && !env.agent_store;
    so.numWorkers = static_cast<size_t>(env.world_size);
    so.waitWorkers = true;  // clients too: each counts itself in, and the server waits for the count
    so.timeout = timeout;
    c10::intrusive_ptr<c10d::Store> tcp = c10::make_intrusive<c10d::TCPStore>(env.master_addr, so);
    impl_->store = tcp;
    if (env.agent_store) impl_->store = c10::make_intrusive<c10d::PrefixStore>(env.store_prefix, tcp);
  } catch (const std::exception& e) {
    throw DistributedError(impl_->Where() + ": rendezvous at " + store_addr + " failed" +
                           (env.rank == 0 ? " (hosting the store; is the port free and did every rank start?)"
                                          : " (is rank 0 running and MASTER_ADDR/MASTER_PORT right?)") +
                           ": " + Truncated(e.what()));
  }
  try {
    auto go = c10d::ProcessGroupGloo::Options::create(timeout);
    if (!env.socket_ifname.empty()) {
      size_t begin = 0;
      while (begin <= env.socket_ifname.size()) {
        const size_t comma = std::min(env.socket_ifname.find(',', begin), env.socket_ifname.size());
        go->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(env.socket_ifname.substr(begin, comma - begin)));
        begin = comma + 1;
      }
    } else {
      go->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    go->threads = 2;  // PyTorch's default for Gloo
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, env.rank, env.world_size, go);
  } catch (const std::exception& e) {
    throw DistributedError(impl_->Where() + ": rendezvous at " + store_addr +
                           " failed: Gloo could not connect every pair of ranks within " +
                           std::to_string(static_cast<int>(options.timeout_s)) +
                           " s (did every rank start? GLOO_SOCKET_IFNAME='" + env.socket_ifname + "'): " +
                           Truncated(e.what()));
  }
  spdlog::info("distributed: all {} ranks connected", env.world_size);
}

Communicator::~Communicator() = default;

int Communicator::rank() const { return impl_->env.rank; }
int Communicator::world_size() const { return impl_->env.world_size; }
const DistributedEnv& Communicator::env() const { return impl_->env; }

void Communicator::Broadcast(const std::vector<torch::Tensor>& tensors, const std::string& what) {
  impl_->Bucketed(tensors, what, [this](std::vector<at::Tensor>& v) {
    c10d::BroadcastOptions o;
    o.rootRank = 0;
    return impl_->group->broadcast(v, o);
  });
}

void Communicator::AllReduceSum(const std::vector<torch::Tensor>& tensors, const std::string& what) {
  impl_->Bucketed(tensors, what, [this](std::vector<at::Tensor>& v) {
    c10d::AllreduceOptions o;
    o.reduceOp = c10d::ReduceOp::SUM;
    return impl_->group->allreduce(v, o);
  });
}

void Communicator::Barrier(const std::string& what) {
  try {
    impl_->group->barrier()->wait();
  } catch (const std::exception& e) {
    impl_->Fail(what, e);
  }
}

}  // namespace skyear
