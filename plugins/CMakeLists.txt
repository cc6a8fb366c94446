# bvhtok::plugins: the codec (and prior) plugin interface and the registry that finds them by name,
# built in or loaded from shared libraries. Knows nothing of torch.
bvhtok_module(plugins
  src/tensor.cpp
  src/registry.cpp
)
target_link_libraries(bvhtok_plugins PUBLIC bvhtok::skeleton PRIVATE ${CMAKE_DL_LIBS})
