list(APPEND AFM_SOURCES
  src/io/registry.cpp
  src/io/native.cpp
  src/io/zip.cpp
  src/io/afm_workshop.cpp
  src/io/ntmdt.cpp
  src/io/chiaro.cpp
  src/io/afmformats.cpp
)
