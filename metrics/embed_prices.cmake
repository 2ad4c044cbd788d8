# Writes a C++ source embedding metrics/prices.yaml, the default price table, so the binary needs
# no data files. Invoked at build time with -DOUT=... -DSRC=.../prices.yaml
file(READ ${SRC} text)
file(WRITE ${OUT}.tmp "// Generated from metrics/prices.yaml by metrics/embed_prices.cmake. Do not edit.\n#include \"metrics/prices.h\"\n\nnamespace horti::metrics {\n\nconst char* DefaultPricesYaml() {\n  return R\"HORTIYAML(${text})HORTIYAML\";\n}\n\n}  // namespace horti::metrics\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
