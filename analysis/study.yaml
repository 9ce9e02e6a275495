# What the study reports, as data: every number and trend statement of its
# text (ids S1..S15, A1..A8), and for each the test that `python -m analysis
# compare` applies to our runs (analysis/compare.py; docs/comparison.md).
# Only the study's values are typed in here; everything of ours is read from
# runs.nc, extrapolations.nc and phi_J.nc.
#
# The study ran 1e-8 <= gammadot <= 1e-4 at N = 1024 (N = 65536 for fig 11c)
# and gives no error bars ("≈" marks its own approximations).
#
# A row: id; kind (number: verdicts agrees/differs, trend: trend-agrees/
# trend-differs); quantity; where (as the study says it); measured (alpha,
# phi, gammadot of the study's statement, machine-readable); stated (the
# study's words); stated_in (where the study states or shows it); needs (the
# regime our data must reach, with why); checks (one or more, all must hold).
#
# needs:
#   max_rate         only our runs at gammadot <= max_rate are used (the study's
#                    highest rate, 1e-4, unless said otherwise)
#   lowest_rate_max  the lowest rate behind our number must be <= this, else the
#                    row is not comparable. The thresholds follow two rules: a
#                    value stated at a rate r needs a run at or below 10 r (a
#                    decade); an extrapolation to gammadot -> 0 needs a ladder
#                    reaching two decades into the study's range (<= 1e-6).
#   highest_rate_min the highest rate behind our number must be >= this
#   why              the reason, printed in the note when a need is not met
# A check may carry its own needs (merged over the row's).
#
# A check: label; study (a number, [lo, hi] for `within`, or a window [lo, hi]
# for `peak`/`trough`/`kink` with `at` the stated position); test; values.
# values:
#   from: runs | extrapolated | phi_J, variable, sign (ours = sign * variable),
#   alpha (a number, a list, all, or ellipsoids = every alpha > 1),
#   alpha_min/alpha_max, phi (a number, phi_J = phi_J(alpha) as the runs used it,
#   lowest), phi_min/phi_max (inclusive), phi_below (exclusive),
#   mu (default .inf), N (default: the most common N of the runs),
#   rate (all, lowest, highest, lowest_common = the lowest rate that every
#   (alpha, phi, mu) of the selection has, or {nearest: r}, each among the runs
#   within max_rate); phi_J only: field (phi_J or phi_J_used), configured
#   (false: leave out the configured values);
#   or ratio: [numerator, denominator], pair: [keys both sides share];
#   or exponent: (runs of p) the local exponent d ln p / d ln gammadot.
# tests:
#   equal    |ours - study| <= 2 ours_err + 0.05 |study| for every value
#   within   every value inside [lo, hi], each bound with that tolerance
#   above / below  every value beyond the bound: margin rule (the tolerance
#            above) or significant (by more than 2 ours_err)
#   peak / trough  the argmax / argmin over x lies in the window, and it stands
#            out from both ends of the range by more than 2 combined errors
#   kink     a continuous two-line fit breaks inside the window with a slope
#            change of more than 2 errors
#   slope    a weighted straight line over x has the sign `study` (negative,
#            positive) by more than 2 errors
# x (peak, trough, kink, slope): alpha (default), phi or log_rate.

study:
  N: 1024
  rates: [1.0e-8, 1.0e-4]

rows:
  - id: S1
    kind: number
    quantity: "phi_J(1.00)"
    where: "spheres"
    measured: {alpha: 1.0, phi: phi_J, gammadot: input}
    stated: "≈ 0.648 (taken from earlier work, an input)"
    stated_in: "study text (an input from earlier work)"
    checks:
      - label: phi_J
        study: 0.648
        test: equal
        values: {from: phi_J, alpha: 1.0, field: phi_J_used}

  - id: S2
    kind: number
    quantity: "phi_J(1.02)"
    where: "alpha = 1.02"
    measured: {alpha: 1.02, phi: phi_J, gammadot: input}
    stated: "0.652 (an input)"
    stated_in: "study text (an input)"
    checks:
      - label: phi_J
        study: 0.652
        test: equal
        values: {from: phi_J, alpha: 1.02, field: phi_J_used}

  - id: S3
    kind: number
    quantity: "contact split (T, X, R) fractions of <vC^2>"
    where: "spheres, phi = 0.648, shown at gammadot = 1e-5 (no significant gammadot dependence)"
    measured: {alpha: 1.0, phi: 0.648, gammadot: 1.0e-5}
    stated: "1.57, -1.13, 0.56"
    stated_in: "study text; fig 4 (spheres' open circles)"
    needs:
      max_rate: 1.0e-4
      lowest_rate_max: 1.0e-4
      why: "a value shown at 1e-5 needs a run within a decade of it"
    checks:
      - label: T
        study: 1.57
        test: equal
        values: {from: runs, variable: frac_T, alpha: 1.0, phi: 0.648, rate: {nearest: 1.0e-5}}
      - label: X
        study: -1.13
        test: equal
        values: {from: runs, variable: frac_X, alpha: 1.0, phi: 0.648, rate: {nearest: 1.0e-5}}
      - label: R
        study: 0.56
        test: equal
        values: {from: runs, variable: frac_R, alpha: 1.0, phi: 0.648, rate: {nearest: 1.0e-5}}

  - id: S4
    kind: number
    quantity: "[T, X, R]0 (extrapolated to gammadot -> 0)"
    where: "alpha = 1.02, phi_J(1.02)"
    measured: {alpha: 1.02, phi: phi_J, gammadot: extrapolated}
    stated: "0.04, -0.02, 0.98"
    stated_in: "study text; fig 6c"
    needs: &extrapolated
      lowest_rate_max: 1.0e-6
      why: "an extrapolation to gammadot -> 0 needs a ladder reaching two decades into the study's range"
    checks:
      - label: T0
        study: 0.04
        test: equal
        values: {from: extrapolated, variable: frac_T, alpha: 1.02, phi: phi_J}
      - label: X0
        study: -0.02
        test: equal
        values: {from: extrapolated, variable: frac_X, alpha: 1.02, phi: phi_J}
      - label: R0
        study: 0.98
        test: equal
        values: {from: extrapolated, variable: frac_R, alpha: 1.02, phi: phi_J}

  - id: S5
    kind: number
    quantity: "[v/w]0"
    where: "alpha = 1.02, phi_J(1.02) (also the density of the minimum of v/w)"
    measured: {alpha: 1.02, phi: phi_J, gammadot: extrapolated}
    stated: "≈ 0.11"
    stated_in: "study text; figs 3c, 6b"
    needs: *extrapolated
    checks:
      - label: "[v/w]0"
        study: 0.11
        test: equal
        values: {from: extrapolated, variable: v_over_w, alpha: 1.02, phi: phi_J}
      - label: "minimum of v/w(phi)"
        # the study's densities next to phi_J(1.02) = 0.652
        study: [0.648, 0.655]
        at: 0.652
        test: trough
        x: phi
        values: {from: runs, variable: v_over_w, alpha: 1.02, rate: lowest}
        needs:
          max_rate: 1.0e-4
          lowest_rate_max: 1.0e-7
          why: "the minimum of v/w at phi_J shows at low shear rates (the study's lowest is 1e-8)"

  - id: S6
    kind: number
    quantity: "W0"
    where: "alpha = 1.02, phi_J(1.02)"
    measured: {alpha: 1.02, phi: phi_J, gammadot: extrapolated}
    stated: "2.25"
    stated_in: "study text; fig 6a"
    needs: *extrapolated
    checks:
      - label: W0
        study: 2.25
        test: equal
        values: {from: extrapolated, variable: W, alpha: 1.02, phi: phi_J}

  - id: S7
    kind: number
    quantity: "-gRT0"
    where: "alpha = 1.02, phi_J(1.02)"
    measured: {alpha: 1.02, phi: phi_J, gammadot: extrapolated}
    stated: "0.045"
    stated_in: "study text; fig 10 (gRT against phi)"
    needs: *extrapolated
    checks:
      - label: "-gRT0"
        study: 0.045
        test: equal
        values: {from: extrapolated, variable: gRT, sign: -1, alpha: 1.02, phi: phi_J}

  - id: S8
    kind: number
    quantity: "gRT"
    where: "spheres and alpha = 1.02, phi < 0.58"
    measured: {alpha: [1.0, 1.02], phi: "< 0.58", gammadot: "1e-8..1e-4"}
    stated: "≈ -0.996"
    stated_in: "study text; fig 10"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: gRT
        study: -0.996
        test: equal
        values: {from: runs, variable: gRT, alpha: [1.0, 1.02], phi_below: 0.58}

  - id: S9
    kind: number
    quantity: "-gRT"
    where: "spheres near phi_J (any gammadot, shown at 1e-5)"
    measured: {alpha: 1.0, phi: phi_J, gammadot: 1.0e-5}
    stated: "≈ 0.6"
    stated_in: "study text; fig 10"
    needs:
      max_rate: 1.0e-4
      lowest_rate_max: 1.0e-4
      why: "a value shown at 1e-5 needs a run within a decade of it"
    checks:
      - label: "-gRT"
        study: 0.6
        test: equal
        values: {from: runs, variable: gRT, sign: -1, alpha: 1.0, phi: phi_J,
                 rate: {nearest: 1.0e-5}}

  - id: S10
    kind: number
    quantity: "-[wz/gammadot]0"
    where: "spheres"
    measured: {alpha: 1.0, phi: phi_J, gammadot: extrapolated}
    stated: "1/2 (exact by symmetry)"
    stated_in: "study text; figs 6d, 11c"
    needs:
      lowest_rate_max: 1.0e-4
      why: "exact by symmetry for spheres, not a property of the low-rate limit: a ladder reaching into the study's range tests it"
    checks:
      - label: "-[wz/gammadot]0"
        study: 0.5
        test: equal
        values: {from: extrapolated, variable: wz_over_gammadot, sign: -1, alpha: 1.0,
                 phi: phi_J}

  - id: S11
    kind: number
    quantity: "v/w"
    where: "spheres, 0.58 <= phi <= 0.66"
    measured: {alpha: 1.0, phi: "0.58..0.66", gammadot: "1e-8..1e-4"}
    stated: "0.4 to 0.9, nearly independent of gammadot"
    stated_in: "study text; fig 3a"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "v/w range"
        study: [0.4, 0.9]
        test: within
        values: {from: runs, variable: v_over_w, alpha: 1.0, phi_min: 0.58, phi_max: 0.66}
      - label: "v/w(highest rate) / v/w(lowest rate) at each phi"
        # "nearly independent" read as within 20 % over our rates (the
        # ellipsoids' v/w changes by a factor of 5, S12)
        study: [0.8, 1.25]
        test: within
        values:
          ratio:
            - {from: runs, variable: v_over_w, alpha: 1.0, phi_min: 0.58, phi_max: 0.66,
               rate: highest}
            - {from: runs, variable: v_over_w, alpha: 1.0, phi_min: 0.58, phi_max: 0.66,
               rate: lowest}
          pair: [phi]

  - id: S12
    kind: number
    quantity: "v/w"
    where: "alpha = 1.02, near phi_J, over 1e-8 <= gammadot <= 1e-4"
    measured: {alpha: 1.02, phi: phi_J, gammadot: "1e-8..1e-4"}
    stated: "changes by a factor of about 5 (falls with gammadot)"
    stated_in: "study text; figs 3b, 3c"
    # "falls with gammadot": v/w falls as gammadot falls, from about the
    # spheres' value at 1e-4 (where the two behave alike) towards [v/w]0 = 0.11
    # (S5), a factor of about 5; so v/w(1e-4) / v/w(1e-8) = 5 and the slope of
    # v/w against log gammadot is positive.
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "v/w(1e-4) / v/w(lowest)"
        study: 5.0
        test: equal
        needs:
          lowest_rate_max: 1.0e-8
          highest_rate_min: 1.0e-4
          why: "a factor over 1e-8..1e-4 needs runs spanning that range"
        values:
          ratio:
            - {from: runs, variable: v_over_w, alpha: 1.02, phi: phi_J, rate: highest}
            - {from: runs, variable: v_over_w, alpha: 1.02, phi: phi_J, rate: lowest}
          pair: []
      - label: "slope of v/w against log10 gammadot"
        study: positive
        test: slope
        x: log_rate
        values: {from: runs, variable: v_over_w, alpha: 1.02, phi: phi_J}
        needs:
          lowest_rate_max: 1.0e-5
          why: "a slope needs at least a decade of rates inside the study's range"

  - id: S13
    kind: number
    quantity: "v"
    where: "alpha = 1.02 vs spheres, each at its phi_J, low shear rates"
    measured: {alpha: [1.02, 1.0], phi: phi_J, gammadot: 1.0e-8}
    stated: "reduced by about 80 % (v/gammadot much lower for the ellipsoids; w/gammadot somewhat higher)"
    stated_in: "study text; fig 8"
    needs:
      max_rate: 1.0e-4
      lowest_rate_max: 1.0e-7
      why: "stated at low shear rates (the study's lowest, 1e-8): needs a run within a decade of it; at 1e-4 the two behave alike"
    checks:
      - label: "v(1.02) / v(1.00)"
        study: 0.2
        test: equal
        values:
          ratio:
            - {from: runs, variable: v, alpha: 1.02, phi: phi_J, rate: lowest_common}
            - {from: runs, variable: v, alpha: 1.0, phi: phi_J, rate: lowest_common}
          pair: [gammadot]
      - label: "w(1.02) / w(1.00)"
        study: 1.0
        test: above
        margin: significant
        values:
          ratio:
            - {from: runs, variable: w, alpha: 1.02, phi: phi_J, rate: lowest_common}
            - {from: runs, variable: w, alpha: 1.0, phi: phi_J, rate: lowest_common}
          pair: [gammadot]

  - id: S14
    kind: number
    quantity: "W"
    where: "alpha = 1.02, lowest gammadot, near phi_J"
    measured: {alpha: 1.02, phi: phi_J, gammadot: 1.0e-8}
    stated: "more than 2; close to 1 at low densities; small increase at high gammadot"
    stated_in: "study text; figs 3d, 11a"
    needs:
      max_rate: 1.0e-4
      lowest_rate_max: 1.0e-7
      why: "stated at the lowest shear rate (1e-8): needs a run within a decade of it"
    checks:
      - label: "W at phi_J"
        study: 2.0
        test: above
        values: {from: runs, variable: W, alpha: 1.02, phi: phi_J, rate: lowest}
      - label: "W at the lowest phi < 0.58"
        study: 1.0
        test: equal
        values: {from: runs, variable: W, alpha: 1.02, phi: lowest, phi_below: 0.58,
                 rate: lowest}
      # "small increase at high gammadot": at the study's top rate W is
      # above 1, but only a little (against more than 2 at its lowest rate).
      - label: "W at phi_J at the study's top rate 1e-4"
        study: 1.0
        test: above
        margin: significant
        values: {from: runs, variable: W, alpha: 1.02, phi: phi_J, rate: {nearest: 1.0e-4}}
        needs:
          lowest_rate_max: 1.0e-4
          why: "the high-rate end of the study's range"

  - id: S15
    kind: number
    quantity: "z"
    where: "spheres, phi < 0.58"
    measured: {alpha: 1.0, phi: "< 0.58", gammadot: "1e-8..1e-4"}
    stated: "below 2 (Bagnold regime, p ~ gammadot^2); above 4 beyond it (Newtonian, p ~ gammadot)"
    stated_in: "study text"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "z, phi < 0.58"
        study: 2.0
        test: below
        values: {from: runs, variable: z, alpha: 1.0, phi_below: 0.58}
      - label: "z, phi >= 0.58"
        study: 4.0
        test: above
        values: {from: runs, variable: z, alpha: 1.0, phi_min: 0.58}
      - label: "d ln p / d ln gammadot, phi < 0.58"
        study: 2.0
        test: equal
        values:
          exponent: {from: runs, variable: p, alpha: 1.0, phi_below: 0.58}
      # Newtonian between phi = 0.58 and jamming, not at phi_J itself
      # (where p ~ gammadot^q with q < 1).
      - label: "d ln p / d ln gammadot, lowest phi in 0.58..0.62"
        study: 1.0
        test: equal
        values:
          exponent: {from: runs, variable: p, alpha: 1.0, phi: lowest, phi_min: 0.58,
                     phi_max: 0.62}

  - id: A1
    kind: trend
    quantity: "W0(alpha)"
    where: "phi_J(alpha), extrapolated to gammadot -> 0"
    measured: {alpha: all, phi: phi_J, gammadot: extrapolated}
    stated: "rises from alpha = 1.02, peaks near alpha ≈ 1.2, then falls, close to 1 at alpha = 2.5"
    stated_in: "study text; fig 6a"
    needs: *extrapolated
    checks:
      - label: "peak of W0(alpha)"
        # the study's aspect ratios next to 1.2
        study: [1.1, 1.3]
        at: 1.2
        test: peak
        values: {from: extrapolated, variable: W, alpha: ellipsoids, phi: phi_J}
      - label: "W0(2.5)"
        study: 1.0
        test: equal
        values: {from: extrapolated, variable: W, alpha: 2.5, phi: phi_J}

  - id: A2
    kind: trend
    quantity: "[v/w]0(alpha)"
    where: "phi_J(alpha), extrapolated to gammadot -> 0"
    measured: {alpha: all, phi: phi_J, gammadot: extrapolated}
    stated: "changes from one linear regime to another at alpha ≈ 1.2"
    stated_in: "study text; fig 6b"
    needs: *extrapolated
    checks:
      - label: "break of [v/w]0(alpha)"
        study: [1.1, 1.3]
        at: 1.2
        test: kink
        values: {from: extrapolated, variable: v_over_w, alpha: all, phi: phi_J}

  - id: A3
    kind: trend
    quantity: "[T, X, R]0(alpha)"
    where: "phi_J(alpha), extrapolated to gammadot -> 0"
    measured: {alpha: ellipsoids, phi: phi_J, gammadot: extrapolated}
    stated: "change character near alpha ≈ 1.2 (less sharply)"
    stated_in: "study text; fig 6c"
    needs: *extrapolated
    checks:
      - label: "break of T0(alpha)"
        study: [1.1, 1.3]
        at: 1.2
        test: kink
        values: {from: extrapolated, variable: frac_T, alpha: ellipsoids, phi: phi_J}
      - label: "break of X0(alpha)"
        study: [1.1, 1.3]
        at: 1.2
        test: kink
        values: {from: extrapolated, variable: frac_X, alpha: ellipsoids, phi: phi_J}
      - label: "break of R0(alpha)"
        study: [1.1, 1.3]
        at: 1.2
        test: kink
        values: {from: extrapolated, variable: frac_R, alpha: ellipsoids, phi: phi_J}

  - id: A4
    kind: trend
    quantity: "-[wz/gammadot]0(alpha)"
    where: "phi_J(alpha), extrapolated to gammadot -> 0"
    measured: {alpha: all, phi: phi_J, gammadot: extrapolated}
    stated: "stays near 1/2 up to alpha ≈ 1.2, then decreases; very low at alpha = 2.5"
    stated_in: "study text; figs 6d, 11c"
    needs: *extrapolated
    checks:
      - label: "-[wz/gammadot]0, alpha <= 1.2"
        study: 0.5
        test: equal
        values: {from: extrapolated, variable: wz_over_gammadot, sign: -1, alpha: all,
                 alpha_max: 1.2, phi: phi_J}
      - label: "slope of -[wz/gammadot]0, alpha >= 1.2"
        study: negative
        test: slope
        values: {from: extrapolated, variable: wz_over_gammadot, sign: -1, alpha: all,
                 alpha_min: 1.2, phi: phi_J}
      - label: "-[wz/gammadot]0(2.5)"
        # "very low" read as below a fifth of the spheres' 1/2
        study: 0.1
        test: below
        values: {from: extrapolated, variable: wz_over_gammadot, sign: -1, alpha: 2.5,
                 phi: phi_J}

  - id: A5
    kind: trend
    quantity: "phi_J(alpha)"
    where: "every alpha"
    measured: {alpha: all, phi: phi_J, gammadot: "1e-8..1e-4"}
    stated: "has its maximum near alpha ≈ 1.5"
    stated_in: "study text; fig 5b"
    needs:
      lowest_rate_max: 1.0e-6
      why: "phi_J is found from the small-rate power law of p, which needs rates reaching two decades into the study's range"
    checks:
      - label: "maximum of phi_J(alpha)"
        # the study's aspect ratios next to 1.5
        study: [1.4, 1.75]
        at: 1.5
        test: peak
        # the configured values (inputs, the study's own) are left out
        values: {from: phi_J, alpha: all, field: phi_J, configured: false}

  - id: A6
    kind: trend
    quantity: "p(alpha)"
    where: "fixed gammadot, phi_J(alpha)"
    measured: {alpha: all, phi: phi_J, gammadot: "any of 1e-8..1e-4"}
    stated: "peaks near alpha ≈ 1.2–1.3"
    stated_in: "study text; fig 5a"
    needs:
      max_rate: 1.0e-4
      why: "at a fixed rate inside the study's range"
    checks:
      - label: "peak of p(alpha) at the lowest common rate"
        study: [1.1, 1.4]
        at: 1.25
        test: peak
        values: {from: runs, variable: p, alpha: all, phi: phi_J, rate: lowest_common}

  - id: A7
    kind: trend
    quantity: "v/w, mu = 0.1 against mu = inf"
    where: "alpha = 1.02, around phi ≈ 0.65 and below phi = 0.62"
    measured: {alpha: 1.02, phi: "0.58..", gammadot: "1e-8..1e-4"}
    stated: "nearly unchanged around phi ≈ 0.65; the only notable difference is a dip below phi = 0.62"
    stated_in: "study text; fig 7"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "v/w(mu=0.1) / v/w(mu=inf), 0.64 <= phi <= 0.66"
        study: 1.0
        test: equal
        values:
          ratio:
            - {from: runs, variable: v_over_w, alpha: 1.02, mu: 0.1, phi_min: 0.64,
               phi_max: 0.66}
            - {from: runs, variable: v_over_w, alpha: 1.02, phi_min: 0.64, phi_max: 0.66}
          pair: [phi, gammadot]
      - label: "v/w(mu=0.1) / v/w(mu=inf), phi < 0.62"
        study: 1.0
        test: below
        margin: significant
        values:
          ratio:
            - {from: runs, variable: v_over_w, alpha: 1.02, mu: 0.1, phi_below: 0.62}
            - {from: runs, variable: v_over_w, alpha: 1.02, phi_below: 0.62}
          pair: [phi, gammadot]

  - id: A8
    kind: trend
    quantity: "vC"
    where: "alpha = 1.02 against spheres, at their phi_J and at phi = 0.648"
    measured: {alpha: [1.02, 1.0], phi: "phi_J; 0.648", gammadot: low}
    stated: "slightly larger for alpha = 1.02 than for spheres at their respective phi_J; lower at the same phi = 0.648"
    stated_in: "study text; fig 9"
    needs:
      max_rate: 1.0e-4
      lowest_rate_max: 1.0e-6
      why: "at 1e-4 spheres and alpha = 1.02 behave alike (the study): the difference needs rates two decades lower"
    checks:
      - label: "vC(1.02) / vC(1.00) at phi_J"
        study: 1.0
        test: above
        margin: significant
        values:
          ratio:
            - {from: runs, variable: vC_over_gammadot, alpha: 1.02, phi: phi_J,
               rate: lowest_common}
            - {from: runs, variable: vC_over_gammadot, alpha: 1.0, phi: phi_J,
               rate: lowest_common}
          pair: [gammadot]
      - label: "vC(1.02) / vC(1.00) at phi = 0.648"
        study: 1.0
        test: below
        margin: significant
        values:
          ratio:
            - {from: runs, variable: vC_over_gammadot, alpha: 1.02, phi: 0.648,
               rate: lowest_common}
            - {from: runs, variable: vC_over_gammadot, alpha: 1.0, phi: 0.648,
               rate: lowest_common}
          pair: [gammadot]
