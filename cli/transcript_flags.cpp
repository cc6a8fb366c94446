#include "transcript_flags.hpp"

namespace bvhtok::cli {

void add_transcript_flags(CLI::App& cmd, TranscriptFlags& flags) {
  cmd.add_flag("--tsv-spaces", flags.tsv_spaces, "Accept TSV transcripts whose fields are separated by spaces, not tabs");
  cmd.add_option("--textgrid-tier", flags.textgrid_tier,
                 "The TextGrid tier that holds the words (default: the tier named 'words' or 'NAME - words', "
                 "else the only interval tier; data-spec/textgrid.md)");
}

TranscriptReadOptions transcript_read_options(const TranscriptFlags& flags) {
  TranscriptReadOptions options;
  options.allow_space_separated = flags.tsv_spaces;
  options.space_separated_remedy = "use --tsv-spaces to accept it";
  options.textgrid_tier = flags.textgrid_tier;
  options.textgrid_tier_remedy = "choose one with --textgrid-tier NAME";
  return options;
}

}  // namespace bvhtok::cli
