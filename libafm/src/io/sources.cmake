list(APPEND AFM_SOURCES
  src/io/registry.cpp
  src/io/native.cpp
  src/io/zip.cpp
  src/io/jpk.cpp
  src/io/jpk_properties.cpp
)
