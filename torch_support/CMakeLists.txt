# bvhtok_torch_support: what the torch plugins (codec/, prior/) share: torch errors as Errors, state layout
# checks, training-state archives, the data-parallel collectives (c10d over Gloo, behind collective.hpp), and
# linear layers on oneDNN (onednn_linear.hpp) and the codec training pass's convolutions (onednn_conv.hpp).
# Static, position-independent and hidden, so each plugin library carries its own copy; only codec/, prior/
# and their tests link it.
add_library(bvhtok_torch_support STATIC
  src/torch_support.cpp
  src/collective.cpp
  src/thread_group.cpp
  src/training_run.cpp
  src/dropout.cpp
  src/mixed_precision.cpp
  src/stochastic_rounding.cpp
  src/onednn_products.cpp
  src/column_sums.cpp
  src/onednn_linear.cpp
  src/onednn_conv.cpp
  src/winograd_conv.cpp
  src/winograd_transforms.cpp
  src/fused_adamw.cpp
  src/adamw_update.cpp
  src/sharded_step.cpp
)
# The update's square root vectorises only without errno (which the precompiled header must not see);
# its short copies stay vector loops (GCC makes them `rep movs`, which runs slower here).
set_source_files_properties(src/adamw_update.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-tree-loop-distribute-patterns"
                            SKIP_PRECOMPILE_HEADERS ON)
set_source_files_properties(src/winograd_transforms.cpp src/column_sums.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_include_directories(bvhtok_torch_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bvhtok_torch_support PUBLIC torch bvhtok::plugins bvhtok::base PRIVATE ${DNNL_LIBRARY})
target_include_directories(bvhtok_torch_support PRIVATE ${DNNL_INCLUDE_DIR})
set_target_properties(bvhtok_torch_support PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_precompile_headers(bvhtok_torch_support PRIVATE <torch/torch.h>)
