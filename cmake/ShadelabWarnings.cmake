# Compile options every shadelab target gets: warnings, the CPU target, sanitizers.
add_library(shadelab_options INTERFACE)
target_compile_options(shadelab_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)
if(SHADELAB_NATIVE)
  target_compile_options(shadelab_options INTERFACE -march=native)
endif()
# Floating point stays IEEE: no -ffast-math, no contraction of a * b + c into fma, so the
# arithmetic the tests check independently is the arithmetic that runs.
target_compile_options(shadelab_options INTERFACE -ffp-contract=off)
# The fuzzers need coverage feedback from the libraries they drive.
if(SHADELAB_BUILD_FUZZERS)
  target_compile_options(shadelab_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(SHADELAB_SANITIZE)
  target_compile_options(shadelab_options INTERFACE -fsanitize=${SHADELAB_SANITIZE}
                         -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(shadelab_options INTERFACE -fsanitize=${SHADELAB_SANITIZE})
endif()
