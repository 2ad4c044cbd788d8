# Writes a C++ source that embeds every built-in scene YAML, so the binary needs no data files.
# Invoked at build time with -DOUT=... -DSCENES=a.yaml,b.yaml -DSRC_DIR=...
string(REPLACE "," ";" SCENES "${SCENES}")
set(body "")
set(names "")
foreach(file IN LISTS SCENES)
  get_filename_component(name ${file} NAME_WE)
  file(READ ${SRC_DIR}/${file} text)
  string(APPEND body "    {\"${name}\", R\"HORTIYAML(${text})HORTIYAML\"},\n")
endforeach()
file(WRITE ${OUT}.tmp "// Generated from scenes/*.yaml by scenes/embed_scenes.cmake. Do not edit.\n#include <map>\n#include <string>\n\nnamespace horti::scenes::internal {\n\nconst std::map<std::string, std::string>& EmbeddedScenes() {\n  static const auto* scenes = new std::map<std::string, std::string>{\n${body}  };\n  return *scenes;\n}\n\n}  // namespace horti::scenes::internal\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
