// The entry points of libbvhtok_codecs.so, the plugin library that holds the built-in torch codecs
// and the FGD feature extractor.
#include "bvhtok/codec/codecs.hpp"

BVHTOK_PLUGIN(registrar) {
  bvhtok::codec::register_codecs(*registrar);
  bvhtok::codec::register_embedders(*registrar);
}
