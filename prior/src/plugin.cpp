// The entry points of libbvhtok_priors.so, the plugin library that holds the built-in torch prior.
#include "bvhtok/prior/priors.hpp"

BVHTOK_PLUGIN(registrar) { bvhtok::prior::register_priors(*registrar); }
