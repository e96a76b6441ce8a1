#!/usr/bin/python3
"""Per-iteration time of pomegranate's Baum-Welch (Debian python3-pomegranate
0.14) on the data and initial model written by bench-train:
  data.f64  T x D frames;  init.f64  pi (K), A (K x K), means (K x D), covs (K x D x D)
Usage: bench-train-pomegranate.py DIR K D T ITERATIONS
Prints one line: wall_s_per_iteration cpu_s_per_iteration log_likelihood_after"""
import sys
import time

import numpy as np
from pomegranate import HiddenMarkovModel, MultivariateGaussianDistribution

d, K, D, T, N = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
X = np.fromfile(d + "/data.f64").reshape(T, D)
p = np.fromfile(d + "/init.f64")
pi, p = p[:K], p[K:]
A, p = p[:K * K].reshape(K, K), p[K * K:]
mu, p = p[:K * D].reshape(K, D), p[K * D:]
cov = p[:K * D * D].reshape(K, D, D)
dists = [MultivariateGaussianDistribution(mu[k].copy(), cov[k].copy()) for k in range(K)]
model = HiddenMarkovModel.from_matrix(A, dists, pi, ends=None, state_names=None)
model.bake()
t0, c0 = time.perf_counter(), time.process_time()
# fit(max_iterations=n) re-estimates n + 1 times (checked against an independent
# numpy Baum-Welch from the same start), so ask for N - 1 to get N re-estimations
model.fit([X], algorithm="baum-welch", max_iterations=N - 1, min_iterations=N - 1,
          stop_threshold=-1e300, n_jobs=1, verbose=False)
t, c = time.perf_counter() - t0, time.process_time() - c0
print("%.6f %.6f %.6f" % (t / N, c / N, model.log_probability(X)))
