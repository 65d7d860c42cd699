# coop_project_target(<target>): warnings-as-errors for code we write (never for generated code).
function(coop_project_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endfunction()
