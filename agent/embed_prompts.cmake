# Writes a C++ source holding the text of every built-in prompt pack, keyed by file name without
# extension, so that `--prompt zero_shot` works from any directory.
# Invoked at build time with -DOUT=<generated .cc> -DPACKS=a.yaml,b.yaml -DSRC_DIR=<folder of PACKS>
string(REPLACE "," ";" PACKS "${PACKS}")
set(entries "")
foreach(file IN LISTS PACKS)
  get_filename_component(pack_name ${file} NAME_WE)
  file(READ ${SRC_DIR}/${file} pack_text)
  string(APPEND entries "      {\"${pack_name}\", R\"HORTIPACK(${pack_text})HORTIPACK\"},\n")
endforeach()
set(source "// Generated from agent/prompts/*.yaml by agent/embed_prompts.cmake. Do not edit.
#include <map>
#include <string>

namespace horti::agent::internal {

const std::map<std::string, std::string>& EmbeddedPromptPacks() {
  static const auto* packs = new std::map<std::string, std::string>{
${entries}  };
  return *packs;
}

}  // namespace horti::agent::internal
")
file(WRITE ${OUT}.tmp "${source}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
