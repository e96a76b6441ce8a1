# Benchmarks (standalone executables, not tests): meson setup -Dbenchmarks=true.
# Each tests/bench/bench-<name>.c is built when present; results go in docs/benchmarks.md.
vp_benchmarks = ['geodesic']
foreach b : vp_benchmarks
  src = 'bench-' + b + '.c'
  if fs.exists(src)
    executable('bench-' + b, src, dependencies : [vp_lib_dep], install : false)
  endif
endforeach
