// The optimisation step of data-parallel training: the ranks' gradients summed, then AdamW, with the
// work shared out between thread ranks instead of repeated on each.
#pragma once

#include <torch/torch.h>

#include "bvhtok/torch_support/collective.hpp"

namespace bvhtok::torch_support {

/// sum_gradients(ranks, module), then optimizer.step(): every rank ends with the same parameters.
/// On thread ranks with a FusedAdamW both run as one pass split between the ranks: each rank adds up
/// the ranks' gradients over its share of the elements (1 / world_size of them, in whole spans),
/// updates those elements of rank 0's parameters and moments, and writes the new values to every
/// rank's parameters. Each rank then does 1 / world_size of the arithmetic and about half of the
/// memory traffic of summing everything and stepping everything itself, and the parameters come out
/// bit-identical to those of the two steps run apart. Rank 0's optimizer then holds the moments of
/// every element; the other ranks' moments stay as they were (only rank 0's optimizer is saved, and
/// thread ranks start every run as copies of rank 0); their step counts advance alike. The gradients
/// themselves are left unsummed.
/// Elsewhere (one process, process ranks, another optimizer): the two steps as named.
void sum_gradients_and_step(Collective& ranks, torch::nn::Module& module, torch::optim::Optimizer& optimizer);

}  // namespace bvhtok::torch_support
