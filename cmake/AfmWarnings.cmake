# Warning and sanitizer flags shared by every target of the project.
add_library(afm_warnings INTERFACE)
target_compile_options(afm_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${AFM_WERROR}>:-Werror>)
if(AFM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
install(TARGETS afm_warnings EXPORT afmTargets)
