# Measured one-run statistical errors (production strain 1) of every summary
# observable, their N scaling and the strain by which they are reliable;
# read by `snakemake estimate` and the cluster runtimes (docs/stopping.md,
# "Expected strains"). Regenerate with the command below.
command: python -m analysis error-per-strain /work/qb1/results/quick/runs /work/ws/results/workstation/runs
  --out workflow/error_per_strain.yaml
reference_N: 1024
max_rate: 0.0001
production_strain: 1.0
run_files: 202
observables:
  W:
    N_exponent: 0.435
    N_exponent_err: 0.11
    N_scenes: 21
    runs: 25
    sigma_1: 0.00921
    sigma_1_relative: 0.00814
    sigma_1_range:
    - 0.00447
    - 0.014
    by_N:
      256:
        runs: 18
        sigma_1: 0.017
        sigma_1_relative: 0.0151
      512:
        runs: 3
        sigma_1: 0.0124
        sigma_1_relative: 0.00926
      1024:
        runs: 4
        sigma_1: 0.00993
        sigma_1_relative: 0.0073
    reliable_strain: null
  elastic_energy:
    N_exponent: 0.631
    N_exponent_err: 0.155
    N_scenes: 22
    runs: 38
    sigma_1: 1.02e-06
    sigma_1_relative: 0.0316
    sigma_1_range:
    - 4.07e-13
    - 2.48e-06
    by_N:
      256:
        runs: 27
        sigma_1: 1.71e-06
        sigma_1_relative: 0.0788
      512:
        runs: 3
        sigma_1: 2.66e-06
        sigma_1_relative: 0.0467
      1024:
        runs: 8
        sigma_1: 1.2e-06
        sigma_1_relative: 0.028
    reliable_strain: null
  eta:
    N_exponent: 0.473
    N_exponent_err: 0.165
    N_scenes: 22
    runs: 38
    sigma_1: 0.151
    sigma_1_relative: 0.0234
    sigma_1_range:
    - 5.72e-05
    - 0.86
    by_N:
      256:
        runs: 27
        sigma_1: 0.202
        sigma_1_relative: 0.0504
      512:
        runs: 3
        sigma_1: 0.219
        sigma_1_relative: 0.0244
      1024:
        runs: 8
        sigma_1: 0.35
        sigma_1_relative: 0.0227
    half_to_whole: 0.77
    reliable_strain:
      1.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      2.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      5.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      0.0001:
        runs: 32
        reliable_fraction: 0.0938
        strain: 1.0
      0.0002:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.0005:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.001:
        runs: 44
        reliable_fraction: 0.0227
        strain: 1.0
      0.002:
        runs: 30
        reliable_fraction: 0.0333
        strain: 1.0
      0.005:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.01:
        runs: 44
        reliable_fraction: 0.0
        strain: 1.0
  frac_R:
    N_exponent: 0.436
    N_exponent_err: 0.152
    N_scenes: 22
    runs: 38
    sigma_1: 0.00483
    sigma_1_relative: 0.00798
    sigma_1_range:
    - 0.00227
    - 3.88
    by_N:
      256:
        runs: 27
        sigma_1: 0.015
        sigma_1_relative: 0.0177
      512:
        runs: 3
        sigma_1: 0.00387
        sigma_1_relative: 0.00618
      1024:
        runs: 8
        sigma_1: 0.00458
        sigma_1_relative: 0.00757
    reliable_strain: null
  frac_T:
    N_exponent: 0.532
    N_exponent_err: 0.113
    N_scenes: 22
    runs: 38
    sigma_1: 0.006
    sigma_1_relative: 0.00495
    sigma_1_range:
    - 0.00236
    - 3.41
    by_N:
      256:
        runs: 27
        sigma_1: 0.0165
        sigma_1_relative: 0.0118
      512:
        runs: 3
        sigma_1: 0.00369
        sigma_1_relative: 0.00561
      1024:
        runs: 8
        sigma_1: 0.00499
        sigma_1_relative: 0.00332
    reliable_strain: null
  frac_X:
    N_exponent: 0.45
    N_exponent_err: 0.14
    N_scenes: 22
    runs: 38
    sigma_1: 0.00936
    sigma_1_relative: 0.0125
    sigma_1_range:
    - 0.00335
    - 7.62
    by_N:
      256:
        runs: 27
        sigma_1: 0.0257
        sigma_1_relative: 0.0317
      512:
        runs: 3
        sigma_1: 0.00548
        sigma_1_relative: 0.0219
      1024:
        runs: 8
        sigma_1: 0.00913
        sigma_1_relative: 0.00849
    reliable_strain: null
  gRT:
    N_exponent: 0.492
    N_exponent_err: 0.132
    N_scenes: 22
    runs: 38
    sigma_1: 0.00224
    sigma_1_relative: 0.00432
    sigma_1_range:
    - 0.000538
    - 0.00621
    by_N:
      256:
        runs: 27
        sigma_1: 0.00463
        sigma_1_relative: 0.00861
      512:
        runs: 3
        sigma_1: 0.00314
        sigma_1_relative: 0.018
      1024:
        runs: 8
        sigma_1: 0.0018
        sigma_1_relative: 0.00311
    reliable_strain: null
  kinetic_energy:
    N_exponent: 0.409
    N_exponent_err: 0.111
    N_scenes: 22
    runs: 38
    sigma_1: 1.28e-09
    sigma_1_relative: 0.0295
    sigma_1_range:
    - 7.37e-11
    - 4.61e-09
    by_N:
      256:
        runs: 27
        sigma_1: 3.44e-09
        sigma_1_relative: 0.0523
      512:
        runs: 3
        sigma_1: 1.08e-09
        sigma_1_relative: 0.0311
      1024:
        runs: 8
        sigma_1: 6.34e-10
        sigma_1_relative: 0.0254
    reliable_strain: null
  p:
    N_exponent: 0.669
    N_exponent_err: 0.143
    N_scenes: 22
    runs: 38
    sigma_1: 3.54e-05
    sigma_1_relative: 0.0166
    sigma_1_range:
    - 5.46e-09
    - 7.48e-05
    by_N:
      256:
        runs: 27
        sigma_1: 6.95e-05
        sigma_1_relative: 0.0459
      512:
        runs: 3
        sigma_1: 9.47e-05
        sigma_1_relative: 0.0238
      1024:
        runs: 8
        sigma_1: 4.93e-05
        sigma_1_relative: 0.0161
    half_to_whole: 0.687
    reliable_strain:
      1.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      2.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      5.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      0.0001:
        runs: 32
        reliable_fraction: 0.0625
        strain: 1.0
      0.0002:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.0005:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.001:
        runs: 44
        reliable_fraction: 0.0
        strain: 1.0
      0.002:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.005:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.01:
        runs: 44
        reliable_fraction: 0.0
        strain: 1.0
  power_balance:
    N_exponent: -0.462
    N_exponent_err: 0.126
    N_scenes: 22
    runs: 38
    sigma_1: 1.34e-06
    sigma_1_relative: 4.55
    sigma_1_range:
    - 6.49e-10
    - 4.92e-06
    by_N:
      256:
        runs: 27
        sigma_1: 7.43e-07
        sigma_1_relative: 2.64
      512:
        runs: 3
        sigma_1: 1.66e-06
        sigma_1_relative: 6.81
      1024:
        runs: 8
        sigma_1: 7.56e-07
        sigma_1_relative: 2.04
    reliable_strain: null
  power_dissipated:
    N_exponent: -0.473
    N_exponent_err: 0.121
    N_scenes: 22
    runs: 38
    sigma_1: 1.56e-06
    sigma_1_relative: 0.0958
    sigma_1_range:
    - 1.06e-09
    - 4.71e-06
    by_N:
      256:
        runs: 27
        sigma_1: 9.69e-07
        sigma_1_relative: 0.0571
      512:
        runs: 3
        sigma_1: 2.03e-06
        sigma_1_relative: 0.0283
      1024:
        runs: 8
        sigma_1: 8.5e-07
        sigma_1_relative: 0.0252
    reliable_strain: null
  power_in:
    N_exponent: -0.527
    N_exponent_err: 0.165
    N_scenes: 22
    runs: 38
    sigma_1: 1.47e-06
    sigma_1_relative: 0.0894
    sigma_1_range:
    - 1.15e-09
    - 4.13e-06
    by_N:
      256:
        runs: 27
        sigma_1: 7.68e-07
        sigma_1_relative: 0.0504
      512:
        runs: 3
        sigma_1: 1.69e-06
        sigma_1_relative: 0.0244
      1024:
        runs: 8
        sigma_1: 6.24e-07
        sigma_1_relative: 0.0227
    half_to_whole: 0.77
    reliable_strain:
      1.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      2.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      5.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      0.0001:
        runs: 32
        reliable_fraction: 0.0938
        strain: 1.0
      0.0002:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.0005:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.001:
        runs: 44
        reliable_fraction: 0.0227
        strain: 1.0
      0.002:
        runs: 30
        reliable_fraction: 0.0333
        strain: 1.0
      0.005:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.01:
        runs: 44
        reliable_fraction: 0.0
        strain: 1.0
  sigma:
    N_exponent: 0.473
    N_exponent_err: 0.165
    N_scenes: 22
    runs: 38
    sigma_1: 1.14e-05
    sigma_1_relative: 0.0234
    sigma_1_range:
    - 5.72e-09
    - 2.67e-05
    by_N:
      256:
        runs: 27
        sigma_1: 2.02e-05
        sigma_1_relative: 0.0504
      512:
        runs: 3
        sigma_1: 2.19e-05
        sigma_1_relative: 0.0244
      1024:
        runs: 8
        sigma_1: 1.12e-05
        sigma_1_relative: 0.0227
    half_to_whole: 0.77
    reliable_strain:
      1.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      2.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      5.0e-05:
        runs: 2
        reliable_fraction: 0.0
        strain: 1.0
      0.0001:
        runs: 32
        reliable_fraction: 0.0938
        strain: 1.0
      0.0002:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.0005:
        runs: 8
        reliable_fraction: 0.0
        strain: 1.0
      0.001:
        runs: 44
        reliable_fraction: 0.0227
        strain: 1.0
      0.002:
        runs: 30
        reliable_fraction: 0.0333
        strain: 1.0
      0.005:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.01:
        runs: 44
        reliable_fraction: 0.0
        strain: 1.0
  v:
    N_exponent: 0.43
    N_exponent_err: 0.0964
    N_scenes: 22
    runs: 38
    sigma_1: 2.68e-06
    sigma_1_relative: 0.0145
    sigma_1_range:
    - 6.69e-07
    - 6.82e-06
    by_N:
      256:
        runs: 27
        sigma_1: 6.06e-06
        sigma_1_relative: 0.0272
      512:
        runs: 3
        sigma_1: 2.61e-06
        sigma_1_relative: 0.0157
      1024:
        runs: 8
        sigma_1: 2.15e-06
        sigma_1_relative: 0.0136
    reliable_strain: null
  vC_over_gammadot:
    N_exponent: 0.492
    N_exponent_err: 0.132
    N_scenes: 22
    runs: 38
    sigma_1: 0.0291
    sigma_1_relative: 0.013
    sigma_1_range:
    - 0.00481
    - 0.128
    by_N:
      256:
        runs: 27
        sigma_1: 0.0517
        sigma_1_relative: 0.0271
      512:
        runs: 3
        sigma_1: 0.0357
        sigma_1_relative: 0.0137
      1024:
        runs: 8
        sigma_1: 0.0532
        sigma_1_relative: 0.0121
    reliable_strain: null
  v_over_w:
    N_exponent: 0.446
    N_exponent_err: 0.115
    N_scenes: 22
    runs: 38
    sigma_1: 0.00363
    sigma_1_relative: 0.00659
    sigma_1_range:
    - 0.00132
    - 0.00555
    by_N:
      256:
        runs: 27
        sigma_1: 0.00664
        sigma_1_relative: 0.0124
      512:
        runs: 3
        sigma_1: 0.00499
        sigma_1_relative: 0.00813
      1024:
        runs: 8
        sigma_1: 0.00481
        sigma_1_relative: 0.00721
    reliable_strain: null
  w:
    N_exponent: 0.516
    N_exponent_err: 0.118
    N_scenes: 22
    runs: 38
    sigma_1: 4.51e-06
    sigma_1_relative: 0.0124
    sigma_1_range:
    - 9.79e-07
    - 1.08e-05
    by_N:
      256:
        runs: 27
        sigma_1: 1.11e-05
        sigma_1_relative: 0.0259
      512:
        runs: 3
        sigma_1: 4.41e-06
        sigma_1_relative: 0.0121
      1024:
        runs: 8
        sigma_1: 3.36e-06
        sigma_1_relative: 0.0131
    reliable_strain: null
  wz_over_gammadot:
    N_exponent: 0.447
    N_exponent_err: 0.127
    N_scenes: 22
    runs: 38
    sigma_1: 0.00955
    sigma_1_relative: 0.02
    sigma_1_range:
    - 0.00419
    - 0.0165
    by_N:
      256:
        runs: 27
        sigma_1: 0.0183
        sigma_1_relative: 0.0362
      512:
        runs: 3
        sigma_1: 0.0115
        sigma_1_relative: 0.0481
      1024:
        runs: 8
        sigma_1: 0.0093
        sigma_1_relative: 0.0187
    half_to_whole: 0.823
    reliable_strain:
      1.0e-05:
        runs: 2
        reliable_fraction: 0.5
        strain: 0.85
      2.0e-05:
        runs: 2
        reliable_fraction: 1.0
        strain: 0.7
      5.0e-05:
        runs: 2
        reliable_fraction: 0.5
        strain: 0.85
      0.0001:
        runs: 32
        reliable_fraction: 0.156
        strain: 1.0
      0.0002:
        runs: 8
        reliable_fraction: 0.125
        strain: 1.0
      0.0005:
        runs: 8
        reliable_fraction: 0.125
        strain: 1.0
      0.001:
        runs: 44
        reliable_fraction: 0.0227
        strain: 1.0
      0.002:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.005:
        runs: 30
        reliable_fraction: 0.0
        strain: 1.0
      0.01:
        runs: 44
        reliable_fraction: 0.0
        strain: 1.0
  z:
    N_exponent: 0.518
    N_exponent_err: 0.106
    N_scenes: 22
    runs: 38
    sigma_1: 0.0124
    sigma_1_relative: 0.00202
    sigma_1_range:
    - 0.00464
    - 0.145
    by_N:
      256:
        runs: 27
        sigma_1: 0.0254
        sigma_1_relative: 0.00585
      512:
        runs: 3
        sigma_1: 0.0132
        sigma_1_relative: 0.00205
      1024:
        runs: 8
        sigma_1: 0.0112
        sigma_1_relative: 0.00176
    reliable_strain: null
