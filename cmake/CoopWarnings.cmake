# coop_project_target(<target>): warnings-as-errors for code we write (never for generated code).
function(coop_project_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  if(COOP_SANITIZE OR COOP_TSAN)
    # GCC 12's flow analysis under the sanitizers' instrumentation reports false
    # maybe-uninitialized warnings inside libstdc++ (std::regex, std::function); the Release
    # build keeps the warning as an error.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()
