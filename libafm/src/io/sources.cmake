list(APPEND AFM_SOURCES
  src/io/registry.cpp
  src/io/native.cpp
  src/io/zip.cpp
)
