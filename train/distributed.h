// Data-parallel communication for the trainer over PyTorch's own c10d engine: a TCPStore
// rendezvous at MASTER_ADDR:MASTER_PORT (hosted by rank 0) and a ProcessGroupGloo. Offers
// what the trainer needs (broadcast from rank 0, bucketed in-place all-reduce, barrier) and
// turns every failure of a peer into a DistributedError that names this rank, the operation
// and, where it can tell, the rank that went away. Include only from torch translation units.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "train/distributed_env.h"

namespace skyear {

// A peer stopped, hung past the timeout or could not be reached.
class DistributedError : public Error {
 public:
  explicit DistributedError(const std::string& what) : Error("distributed: " + what) {}
};

class Communicator {
 public:
  // Rendezvous of all world_size ranks; throws DistributedError if they do not all arrive
  // within options.timeout_s.
  Communicator(const DistributedEnv& env, const DistributedOptions& options);
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const;
  int world_size() const;
  const DistributedEnv& env() const;

  // Every rank's tensors take rank 0's values (in place). `what` names the operation in
  // errors ("initial parameters").
  void Broadcast(const std::vector<torch::Tensor>& tensors, const std::string& what);
  // In-place sum over ranks of each tensor, sent in buckets of about options.bucket_mb
  // (tensors of one dtype flattened together; all buckets in flight at once).
  void AllReduceSum(const std::vector<torch::Tensor>& tensors, const std::string& what);
  void Barrier(const std::string& what);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyear
