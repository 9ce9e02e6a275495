# What the study reports, as data: every number and trend statement of its
# text (ids S1..S15, A1..A8; ../shared/STUDY.md), and for each the test that
# `python -m analysis compare` applies to our runs (analysis/compare.py;
# docs/comparison.md). Only the study's values are typed in here; everything
# of ours is read from runs.nc, extrapolations.nc and phi_J.nc.
#
# The study ran 1e-8 <= gammadot <= 1e-4 at N = 1024 (N = 65536 for fig 11c)
# and gives no error bars ("≈" marks its own approximations).
#
# A row: id; kind (number: verdicts agrees/differs, trend: trend-agrees/
# trend-differs; either may be inconclusive, not-comparable or input);
# quantity; where (as the study says it); measured (alpha, phi, gammadot of
# the study's statement, machine-readable); stated (the study's words);
# stated_in (where the study states or shows it); needs (the regime our data
# must reach, with why); checks (one or more, all must hold).
#
# needs:
#   max_rate         only our runs at gammadot <= max_rate are used (the study's
#                    highest rate, 1e-4, unless said otherwise)
#   lowest_rate_max  the lowest rate behind our number must be <= this, else the
#                    check is not comparable; tested for each group of runs on
#                    its own (each alpha of a trend, each fit, each scene), so
#                    that one alpha reaching it qualifies no other. The
#                    thresholds follow two rules: a value stated at a rate r
#                    needs a run at or below 10 r (a decade); an extrapolation
#                    to gammadot -> 0 needs a ladder reaching two decades into
#                    the study's range (<= 1e-6). A statement about the lowest
#                    rate that grows as the rate falls ("more than a factor of
#                    two at 1e-8") needs that rate itself.
#   highest_rate_min the highest rate behind our number must be >= this
#   why              the reason, printed in the note when a need is not met
# A check may carry its own needs (merged over the row's).
#
# A check: label; study (a number, [lo, hi] for `within`, or a window [lo, hi]
# for `peak`/`trough`/`kink` with `at` the stated position); test; values;
# printed (the study's number as it prints it, "≈" kept: shown in the table,
# and its last digit gives the rounding; left out where the number is our
# reading of a statement, e.g. "close to 1"); unit (the unit of that last
# digit where `printed` does not show the number itself, e.g. "about five":
# 1; 0 for an exact value); relative (the relative part of the tolerance,
# default 0.05).
# values:
#   from: runs | extrapolated | phi_J, variable, sign (ours = sign * variable),
#   alpha (a number, a list, all, or ellipsoids = every alpha > 1),
#   alpha_min/alpha_max, phi (a number, phi_J = phi_J(alpha) as the runs used it,
#   lowest), phi_min/phi_max (inclusive), phi_below (exclusive),
#   mu (default .inf), N (default: the most common N of the runs),
#   rate (all, lowest, highest, lowest_common = the lowest rate that every
#   (alpha, phi, mu) of the selection has, or {nearest: r}, each among the runs
#   within max_rate); phi_J only: field (phi_J: the value found, default, or
#   phi_J_used: the value the runs used), configured (false: leave out the
#   configured values). A phi_J that is configured is our input: the check's
#   verdict is `input`, outside the tally;
#   or ratio: [numerator, denominator], pair: [keys both sides share];
#   or exponent: (runs of p) the local exponent d ln p / d ln gammadot.
# tests (tolerance = max(relative |study|, unit / 2) for equal, within,
# departs; relative |bound| for bounds; "2 err" is two of our one-sigma
# errors):
#   equal    |ours - study| <= 2 ours_err + tolerance for every value (differs
#            when farther; no error and farther than the tolerance:
#            inconclusive)
#   within   every value inside [lo, hi], each bound with that tolerance;
#            margin: significant: inside by more than 2 ours_err (outside by
#            as much differs, else inconclusive)
#   above / below  every value beyond the bound: margin rule (within 5 % + 2
#            err) or significant (by more than 2 ours_err; on the other side by
#            as much differs, else inconclusive)
#   departs  some value differs from study by more than tolerance + 2 err
#            (agrees); every value within the tolerance by more than 2 err
#            (differs); else inconclusive
#   peak / trough  the argmax / argmin over x lies in the window and stands out
#            from both ends of the range by more than 2 combined errors
#            (agrees); it lies outside and beyond every value in the window by
#            as much (differs); else inconclusive
#   kink     a continuous two-line fit breaks inside the window with a slope
#            change of more than 2 errors (agrees); outside it, significant and
#            better by chi2 > 4 than any break inside (differs); else
#            inconclusive
#   slope    a weighted straight line over x has the sign `study` (negative,
#            positive) by more than 2 errors (agrees), the other sign by as
#            much (differs), else inconclusive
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
    # configured (as at every scale so far): our input, verdict `input`;
    # determined from our scans: compared with the earlier work's value
    needs: &phi_J_needs
      lowest_rate_max: 1.0e-6
      why: "phi_J is found from the small-rate power law of p, which needs rates reaching two decades into the study's range"
    checks:
      - label: phi_J
        study: 0.648
        printed: "≈ 0.648"
        # 5 % of a jamming density (0.03) would cover the whole dense range:
        # only the study's digits and our error count
        relative: 0
        test: equal
        values: {from: phi_J, alpha: 1.0}

  - id: S2
    kind: number
    quantity: "phi_J(1.02)"
    where: "alpha = 1.02"
    measured: {alpha: 1.02, phi: phi_J, gammadot: "1e-8..1e-4"}
    stated: "0.652, the study's own approximate estimate (the density where p(gammadot) behaves as p(gammadot; 1.00) at phi_J(1.00))"
    stated_in: "study text, Sec. IV A"
    # compared where our pipeline determines phi_J(1.02) by the study's
    # recipe; where it is configured there is nothing to compare (`input`)
    needs: *phi_J_needs
    checks:
      - label: phi_J
        study: 0.652
        printed: "0.652"
        relative: 0
        test: equal
        values: {from: phi_J, alpha: 1.02}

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
        printed: "1.57"
        test: equal
        values: {from: runs, variable: frac_T, alpha: 1.0, phi: 0.648, rate: {nearest: 1.0e-5}}
      - label: X
        study: -1.13
        printed: "-1.13"
        test: equal
        values: {from: runs, variable: frac_X, alpha: 1.0, phi: 0.648, rate: {nearest: 1.0e-5}}
      - label: R
        study: 0.56
        printed: "0.56"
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
        printed: "0.04"
        test: equal
        values: {from: extrapolated, variable: frac_T, alpha: 1.02, phi: phi_J}
      - label: X0
        study: -0.02
        printed: "-0.02"
        test: equal
        values: {from: extrapolated, variable: frac_X, alpha: 1.02, phi: phi_J}
      - label: R0
        study: 0.98
        printed: "0.98"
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
        printed: "≈ 0.11"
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
        printed: "2.25"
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
        printed: "0.045"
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
        printed: "≈ -0.996"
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
        printed: "≈ 0.6"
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
        printed: "1/2, exact by symmetry"
        unit: 0
        test: equal
        values: {from: extrapolated, variable: wz_over_gammadot, sign: -1, alpha: 1.0,
                 phi: phi_J}

  - id: S11
    kind: number
    quantity: "v/w"
    where: "spheres, the density window of fig 3(a): phi >= 0.60 (fig 4's window; phi = 0.58 is at the Bagnold jump of S15)"
    measured: {alpha: 1.0, phi: "0.60..0.66", gammadot: "1e-8..1e-4"}
    stated: "0.4 to 0.9 across that window, nearly independent of gammadot"
    stated_in: "study text; fig 3a"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "v/w range"
        study: [0.4, 0.9]
        printed: "0.4 to 0.9"
        test: within
        values: {from: runs, variable: v_over_w, alpha: 1.0, phi_min: 0.60, phi_max: 0.66}
      - label: "v/w(highest rate) / v/w(lowest rate) at each phi"
        # "nearly independent" read as within 20 % over our rates (the
        # ellipsoids' v/w changes by a factor of 5, S12)
        study: [0.8, 1.25]
        test: within
        values:
          ratio:
            - {from: runs, variable: v_over_w, alpha: 1.0, phi_min: 0.60, phi_max: 0.66,
               rate: highest}
            - {from: runs, variable: v_over_w, alpha: 1.0, phi_min: 0.60, phi_max: 0.66,
               rate: lowest}
          pair: [phi]

  - id: S12
    kind: number
    quantity: "v/w"
    where: "alpha = 1.02, near phi_J, over 1e-8 <= gammadot <= 1e-4"
    measured: {alpha: 1.02, phi: phi_J, gammadot: "1e-8..1e-4"}
    stated: "changes by a factor of about five over that range: it decreases as gammadot decreases (larger at 1e-4, smaller at 1e-8)"
    stated_in: "study text; figs 3b, 3c"
    # from about the spheres' value at 1e-4 (where the two behave alike)
    # towards [v/w]0 = 0.11 (S5): v/w(1e-4) / v/w(1e-8) = 5, and the slope of
    # v/w against log gammadot is positive.
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "v/w(1e-4) / v/w(1e-8)"
        study: 5.0
        printed: "a factor of about five"
        unit: 1
        test: equal
        needs:
          lowest_rate_max: 1.0e-8
          highest_rate_min: 1.0e-4
          why: "a factor over 1e-8..1e-4 needs runs at both ends of that range"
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
        printed: "reduced by about 80 %"
        unit: 0.1
        test: equal
        values:
          ratio:
            - {from: runs, variable: v, alpha: 1.02, phi: phi_J, rate: lowest_common}
            - {from: runs, variable: v, alpha: 1.0, phi: phi_J, rate: lowest_common}
          pair: [gammadot]
      - label: "w(1.02) / w(1.00)"
        study: 1.0
        printed: "somewhat higher"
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
    where: "alpha = 1.02 vs phi (fig 3(d))"
    measured: {alpha: 1.02, phi: "low; phi_J", gammadot: "1e-8; 1e-4"}
    stated: "close to 1 at low densities; rises near phi_J: the rise is small at high gammadot (1e-4) and more than a factor of two at the lowest rate (1e-8)"
    stated_in: "study text; figs 3d, 11a"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "rise W(phi_J) / W(lowest phi) at the lowest rate"
        study: 2.0
        printed: "more than a factor of two at 1e-8"
        test: above
        values:
          ratio:
            - {from: runs, variable: W, alpha: 1.02, phi: phi_J, rate: lowest_common}
            - {from: runs, variable: W, alpha: 1.02, phi: lowest, phi_below: 0.58,
               rate: lowest_common}
          pair: [gammadot]
        needs:
          lowest_rate_max: 1.0e-8
          why: "stated at the study's lowest rate 1e-8, where the rise is largest: a higher rate can show a smaller rise"
      - label: "W at the lowest phi < 0.58"
        # "close to 1" read with the relative rule, at each of our rates
        study: 1.0
        test: equal
        values: {from: runs, variable: W, alpha: 1.02, phi: lowest, phi_below: 0.58}
      - label: "rise W(phi_J) / W(lowest phi) at 1e-4"
        # "small" against the factor of more than two at 1e-8: a rise, and
        # less than that factor
        study: [1.0, 2.0]
        printed: "small"
        test: within
        margin: significant
        values:
          ratio:
            - {from: runs, variable: W, alpha: 1.02, phi: phi_J, rate: {nearest: 1.0e-4}}
            - {from: runs, variable: W, alpha: 1.02, phi: lowest, phi_below: 0.58,
               rate: {nearest: 1.0e-4}}
          pair: [gammadot]
        needs:
          highest_rate_min: 1.0e-4
          why: "stated at the study's top rate 1e-4"

  - id: S15
    kind: number
    quantity: "z"
    where: "spheres and ellipsoids, phi < 0.58 vs above, away from the jump at 0.58"
    measured: {alpha: [1.0, 1.02], phi: "<= 0.55; >= 0.60", gammadot: "1e-8..1e-4"}
    stated: "below 2 for phi < 0.58 (Bagnold regime, p ~ gammadot^2); then a jump to z > 4 (Newtonian, p ~ gammadot)"
    stated_in: "study text"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "z, phi <= 0.55"
        study: 2.0
        printed: "below 2"
        test: below
        values: {from: runs, variable: z, alpha: [1.0, 1.02], phi_max: 0.55}
      - label: "z, phi >= 0.60"
        study: 4.0
        printed: "z > 4"
        test: above
        values: {from: runs, variable: z, alpha: [1.0, 1.02], phi_min: 0.60}
      - label: "d ln p / d ln gammadot, phi <= 0.55"
        study: 2.0
        test: equal
        values:
          exponent: {from: runs, variable: p, alpha: [1.0, 1.02], phi_max: 0.55}
      # Newtonian above the jump and below jamming, not at phi_J itself
      # (where p ~ gammadot^q with q < 1).
      - label: "d ln p / d ln gammadot, lowest phi in 0.60..0.62"
        study: 1.0
        test: equal
        values:
          exponent: {from: runs, variable: p, alpha: [1.0, 1.02], phi: lowest,
                     phi_min: 0.60, phi_max: 0.62}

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
        printed: "≈ 1.2"
        test: peak
        values: {from: extrapolated, variable: W, alpha: ellipsoids, phi: phi_J}
      - label: "W0(2.5)"
        # "close to 1", read with the relative rule
        study: 1.0
        test: equal
        values: {from: extrapolated, variable: W, alpha: 2.5, phi: phi_J}

  - id: A2
    kind: trend
    quantity: "[v/w]0(alpha)"
    where: "phi_J(alpha), extrapolated to gammadot -> 0, ellipsoids (alpha = 1 is \"altogether different\")"
    measured: {alpha: ellipsoids, phi: phi_J, gammadot: extrapolated}
    stated: "changes from one linear regime to another at alpha ≈ 1.2"
    stated_in: "study text; fig 6b"
    needs: *extrapolated
    checks:
      - label: "break of [v/w]0(alpha)"
        study: [1.1, 1.3]
        at: 1.2
        printed: "≈ 1.2"
        test: kink
        values: {from: extrapolated, variable: v_over_w, alpha: ellipsoids, phi: phi_J}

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
        # "near 1/2", read with the relative rule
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
        printed: "very low"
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
    # the rates of each alpha's phi_J scan (phi_J.nc), each on its own
    needs: *phi_J_needs
    checks:
      - label: "maximum of phi_J(alpha)"
        # the study's aspect ratios next to 1.5
        study: [1.4, 1.75]
        at: 1.5
        printed: "≈ 1.5"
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
        printed: "≈ 1.2–1.3"
        test: peak
        values: {from: runs, variable: p, alpha: all, phi: phi_J, rate: lowest_common}

  - id: A7
    kind: trend
    quantity: "v/w, mu = 0.1 against mu = inf"
    where: "alpha = 1.02, at and close to phi ≈ 0.652, and below phi = 0.62"
    measured: {alpha: 1.02, phi: "0.64..0.66; < 0.62", gammadot: "1e-8..1e-4"}
    stated: "nearly unchanged at and close to phi ≈ 0.652; some differences start to be visible below phi = 0.62 (no sign given)"
    stated_in: "study text; fig 7"
    needs:
      max_rate: 1.0e-4
      why: "the study's statement covers its rates 1e-8..1e-4"
    checks:
      - label: "v/w(mu=0.1) / v/w(mu=inf), 0.64 <= phi <= 0.66"
        # "nearly unchanged", read with the relative rule
        study: 1.0
        test: equal
        values:
          ratio:
            - {from: runs, variable: v_over_w, alpha: 1.02, mu: 0.1, phi_min: 0.64,
               phi_max: 0.66}
            - {from: runs, variable: v_over_w, alpha: 1.02, phi_min: 0.64, phi_max: 0.66}
          pair: [phi, gammadot]
      - label: "v/w(mu=0.1) / v/w(mu=inf), phi < 0.62"
        # a visible difference at some (phi, gammadot) below 0.62, of either
        # sign; not at every one
        study: 1.0
        printed: "some differences start to be visible"
        test: departs
        unit: 0
        needs:
          lowest_rate_max: 1.0e-7
          why: "a difference may show at low rates only: to find none, our rates must reach the study's low end"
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
        printed: "slightly larger"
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
        printed: "lower"
        test: below
        margin: significant
        values:
          ratio:
            - {from: runs, variable: vC_over_gammadot, alpha: 1.02, phi: 0.648,
               rate: lowest_common}
            - {from: runs, variable: vC_over_gammadot, alpha: 1.0, phi: 0.648,
               rate: lowest_common}
          pair: [gammadot]
