# kiln_options: warnings on for our own code, sanitizers when asked; linked by every kiln target.
add_library(kiln_options INTERFACE)
target_compile_options(kiln_options INTERFACE -Wall -Wextra -Wpedantic)
# Nothing reads errno after a math call or the floating-point exception flags. Without these,
# every sqrt carries a branch to set errno, selects between float expressions count as control
# flow, and the ray generators' lane loops do not vectorize. Neither changes a computed value.
target_compile_options(kiln_options INTERFACE -fno-math-errno -fno-trapping-math)
if(KILN_FUZZ)
  target_compile_options(kiln_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  target_link_options(kiln_options INTERFACE -fsanitize=address,undefined)
endif()
if(KILN_SANITIZE)
  target_compile_options(kiln_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(kiln_options INTERFACE -fsanitize=address,undefined)
endif()

# One library per pipeline stage; sources are the .cpp files of <module>/src.
function(kiln_module name)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(${name} STATIC ${_sources})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE kiln_options)
endfunction()
