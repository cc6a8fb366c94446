// The flags of every command that reads transcripts (clean, dataset build, generate): how TSV fields
// may be separated and which TextGrid tier holds the words.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "bvhtok/motion/transcript.hpp"

namespace bvhtok::cli {

/// How a command reads transcripts, as its flags say.
struct TranscriptFlags {
  bool tsv_spaces = false;    ///< --tsv-spaces
  std::string textgrid_tier;  ///< --textgrid-tier (empty: the default choice)
};

/// Adds --tsv-spaces and --textgrid-tier to `cmd`, filling `flags`.
void add_transcript_flags(CLI::App& cmd, TranscriptFlags& flags);

/// The reader options the flags ask for; the refusals they can cure name the flags.
TranscriptReadOptions transcript_read_options(const TranscriptFlags& flags);

}  // namespace bvhtok::cli
