# Every number Snoeijer et al., PRE 70, 011301 (2004) states in its text, captions and tables,
# transcribed from ../shared/paper/force-networks-in-granular-media.tex.  `key` names the
# reproduced quantity computed by granstat.reproduction; `where` says where the paper states it.
# Inputs of the simulation (1100 realizations, 1180 particles, width 24, radii) are not listed.
# `precision`: how exactly the paper states the number.  Default: half a unit of the last printed
# digit (0.52 -> 0.005); given explicitly where the paper says "around", "~" or "up to", and 0 for
# exact theoretical values.  Deviations are measured against sqrt(std_error^2 + precision^2).
# `source`: what the reproduced number depends on -- the packing simulations (default), the
# q-model (`qmodel`), or only the paper's own printed inputs recomputed (`arithmetic`, Table I);
# the comparison counts each separately.
# `reading_of`: the entry reads the same statement of the paper as another key differently (a
# second reading of its words, another region it leaves unstated, the finite-depth prediction);
# a number that disagrees is "explained by" an agreeing reading of the same statement.
values:
  - {key: max_overlap_bulk, value: 0.02, precision: 0.005, where: "Sec. II-B: deformations up to 2 %", quantity: "largest interparticle overlap / d (amorphous)"}
  - {key: pf_peak_bulk, value: 0.7, precision: 0.05, where: "Sec. II-B: small peak around f = 0.7", quantity: "position of the maximum of bulk P(f)"}
  - {key: phi_l2l_low, value: 1.0472, precision: 0.05, where: "Sec. II-C: layer-to-layer angles around pi/3", quantity: "mean layer-to-layer angle for phi < pi/2 (rad)"}
  - {key: phi_l2l_high, value: 2.0944, precision: 0.05, where: "Sec. II-C: and 2 pi/3", quantity: "mean layer-to-layer angle for phi > pi/2 (rad)"}
  - {key: sin_phi_l2l, value: 0.866, precision: 0.02, where: "Sec. II-C: sin(phi) concentrated around sqrt(3)/2", quantity: "mean sin(phi) of layer-to-layer forces"}
  - {key: rho_bulk_0, value: 0.01, where: "Fig. 5 caption, Sec. III-B", quantity: "bulk rho_0 (amorphous)"}
  - {key: rho_bulk_1, value: 0.11, where: "Fig. 5 caption, Sec. III-B", quantity: "bulk rho_1 (amorphous)"}
  - {key: rho_bulk_2, value: 0.52, where: "Fig. 5 caption, Sec. III-B", quantity: "bulk rho_2 (amorphous)"}
  - {key: rho_bulk_3, value: 0.36, where: "Fig. 5 caption, Sec. III-B", quantity: "bulk rho_3 (amorphous)"}
  - {key: rho_bottom_0, value: 0.08, where: "Fig. 5 caption, Sec. III-B", quantity: "bottom rho_0 (amorphous, intralayer excluded)"}
  - {key: rho_bottom_1, value: 0.46, where: "Fig. 5 caption, Sec. III-B", quantity: "bottom rho_1 (amorphous, intralayer excluded)"}
  - {key: rho_bottom_2, value: 0.44, where: "Fig. 5 caption, Sec. III-B", quantity: "bottom rho_2 (amorphous, intralayer excluded)"}
  - {key: rho_bottom_3, value: 0.02, where: "Fig. 5 caption, Sec. III-B", quantity: "bottom rho_3 (amorphous, intralayer excluded)"}
  - {key: rho_crystal_1, value: 0.1, precision: 0.05, where: "Sec. IV-A (region not stated)", quantity: "crystalline rho_1, bulk 10 <= h < 30"}
  - {key: rho_crystal_2, value: 0.9, precision: 0.05, where: "Sec. IV-A (region not stated)", quantity: "crystalline rho_2, bulk 10 <= h < 30"}
  - {key: rho_crystal_deep_1, value: 0.1, precision: 0.05, where: "Sec. IV-A (region not stated)", quantity: "crystalline rho_1, 1 <= h < 10 above the bottom layer", reading_of: rho_crystal_1}
  - {key: rho_crystal_deep_2, value: 0.9, precision: 0.05, where: "Sec. IV-A (region not stated)", quantity: "crystalline rho_2, 1 <= h < 10 above the bottom layer", reading_of: rho_crystal_2}
  - {key: pf_crystal_vs_amorphous, value: 1.0, precision: 0.0, where: "Sec. IV-A: the crystal's P(f) indistinguishable from the amorphous one", quantity: "chi2/dof of crystal against amorphous bulk P(f), f < 4"}
  - {key: pf_crystal_vs_amorphous_no_intralayer, value: 1.0, precision: 0.0, where: "Sec. IV-A (which contacts count is not stated)", quantity: "chi2/dof of crystal against amorphous bulk P(f), intralayer contacts excluded", reading_of: pf_crystal_vs_amorphous}
  - {key: pf_crystal_vs_amorphous_deep, value: 1.0, precision: 0.0, where: "Sec. IV-A (region not stated)", quantity: "chi2/dof of crystal against amorphous P(f), 1 <= h < 10", reading_of: pf_crystal_vs_amorphous}
  - {key: pf_crystal_vs_amorphous_deep_no_intralayer, value: 1.0, precision: 0.0, where: "Sec. IV-A (region and contacts not stated)", quantity: "chi2/dof of crystal against amorphous P(f), 1 <= h < 10, intralayer excluded", reading_of: pf_crystal_vs_amorphous}
  - {key: pf_l2l_plateau, value: 1.0, precision: 0.1, where: "Sec. II-B: the peak becomes a plateau for the layer-to-layer forces", quantity: "layer-to-layer P(f): max on [0.3, 1.2] over the level on [0.1, 0.2]"}
  - {key: pf_l2l_plateau_topological, value: 1.0, precision: 0.1, where: "Sec. II-B (the bottom rule is not stated)", quantity: "the same, layer-to-layer under the topological rule", reading_of: pf_l2l_plateau}
  - {key: rho_crystal_bottom_1, value: 0.1, precision: 0.05, where: "Sec. IV-A (region not stated)", quantity: "crystalline rho_1, bottom layer", reading_of: rho_crystal_1}
  - {key: rho_crystal_bottom_2, value: 0.9, precision: 0.05, where: "Sec. IV-A (region not stated)", quantity: "crystalline rho_2, bottom layer", reading_of: rho_crystal_2}
  - {key: table1_25_nc_eq, value: 1.05, where: "Table I, 25 %", quantity: "<n_c>, rho_2 = rho_3", source: arithmetic}
  - {key: table1_25_alpha_eq, value: 2.29, where: "Table I, 25 %", quantity: "alpha-hat, rho_2 = rho_3", source: arithmetic}
  - {key: table1_25_nc_zero, value: 0.96, where: "Table I, 25 %", quantity: "<n_c>, rho_3 = 0", source: arithmetic}
  - {key: table1_25_alpha_zero, value: 2.51, where: "Table I, 25 %", quantity: "alpha-hat, rho_3 = 0", source: arithmetic}
  - {key: table1_30_nc_eq, value: 1.60, where: "Table I, 30 %", quantity: "<n_c>, rho_2 = rho_3", source: arithmetic}
  - {key: table1_30_alpha_eq, value: 1.63, where: "Table I, 30 %", quantity: "alpha-hat, rho_2 = rho_3", source: arithmetic}
  - {key: table1_30_nc_zero, value: 1.33, where: "Table I, 30 %", quantity: "<n_c>, rho_3 = 0", source: arithmetic}
  - {key: table1_30_alpha_zero, value: 1.96, where: "Table I, 30 %", quantity: "alpha-hat, rho_3 = 0", source: arithmetic}
  - {key: table1_37_nc_eq, value: 1.88, where: "Table I, 37 %", quantity: "<n_c>, rho_2 = rho_3", source: arithmetic}
  - {key: table1_37_alpha_eq, value: 1.49, where: "Table I, 37 %", quantity: "alpha-hat, rho_2 = rho_3", source: arithmetic}
  - {key: table1_37_nc_zero, value: 1.54, where: "Table I, 37 %", quantity: "<n_c>, rho_3 = 0", source: arithmetic}
  - {key: table1_37_alpha_zero, value: 1.81, where: "Table I, 37 %", quantity: "alpha-hat, rho_3 = 0", source: arithmetic}
  - {key: table1_45_nc_eq, value: 2.42, where: "Table I, 45 %", quantity: "<n_c>, rho_2 = rho_3", source: arithmetic}
  - {key: table1_45_alpha_eq, value: 1.57, where: "Table I, 45 %", quantity: "alpha-hat, rho_2 = rho_3", source: arithmetic}
  - {key: table1_45_nc_zero, value: 1.95, where: "Table I, 45 %", quantity: "<n_c>, rho_3 = 0", source: arithmetic}
  - {key: table1_45_alpha_zero, value: 1.95, where: "Table I, 45 %", quantity: "alpha-hat, rho_3 = 0", source: arithmetic}
  - {key: table1_alpha_rms, value: 0.18, where: "Sec. IV-B: rms deviation in alpha-hat only 18 %", quantity: "relative rms deviation of the eight alpha-hat of Table I", source: arithmetic}
  - {key: table2_0_2, value: 0.6, where: "Table II", quantity: "rho_{n_c=0, n_b=2} (%)"}
  - {key: table2_1_1, value: 0.3, where: "Table II", quantity: "rho_{1,1} (%)"}
  - {key: table2_1_2, value: 5.6, where: "Table II", quantity: "rho_{1,2} (%)"}
  - {key: table2_1_3, value: 4.7, where: "Table II", quantity: "rho_{1,3} (%)"}
  - {key: table2_1_4, value: 0.2, where: "Table II", quantity: "rho_{1,4} (%)"}
  - {key: table2_2_1, value: 4.7, where: "Table II", quantity: "rho_{2,1} (%)"}
  - {key: table2_2_2, value: 26.1, where: "Table II", quantity: "rho_{2,2} (%)"}
  - {key: table2_2_3, value: 20.5, where: "Table II", quantity: "rho_{2,3} (%)"}
  - {key: table2_2_4, value: 0.7, where: "Table II", quantity: "rho_{2,4} (%)"}
  - {key: table2_3_1, value: 5.1, where: "Table II", quantity: "rho_{3,1} (%)"}
  - {key: table2_3_2, value: 21.6, where: "Table II", quantity: "rho_{3,2} (%)"}
  - {key: table2_3_3, value: 8.9, where: "Table II", quantity: "rho_{3,3} (%)"}
  - {key: table2_4_1, value: 0.3, where: "Table II", quantity: "rho_{4,1} (%)"}
  - {key: table2_4_2, value: 0.7, where: "Table II", quantity: "rho_{4,2} (%)"}
  - {key: table2_zeros, value: 0.0, precision: 0.3, where: "Table II: the eleven cells printed as 0", quantity: "sum of those cells (%)"}
  - {key: coordination_bulk, value: 4.51, where: "Table II caption", quantity: "<n_c + n_b> (amorphous bulk)"}
  - {key: q_rho_bulk_0, value: 0.00, where: "Fig. 10 caption (p = 0.3)", quantity: "q-model bulk rho_0", source: qmodel}
  - {key: q_rho_bulk_1, value: 0.03, where: "Fig. 10 caption (p = 0.3)", quantity: "q-model bulk rho_1", source: qmodel}
  - {key: q_rho_bulk_2, value: 0.24, where: "Fig. 10 caption (p = 0.3)", quantity: "q-model bulk rho_2", source: qmodel}
  - {key: q_rho_bulk_3, value: 0.73, where: "Fig. 10 caption (p = 0.3)", quantity: "q-model bulk rho_3", source: qmodel}
  - {key: q_rho_bottom_0, value: 0.03, where: "Fig. 10 caption (p = 0.9)", quantity: "q-model bottom rho_0", source: qmodel}
  - {key: q_rho_bottom_1, value: 0.19, where: "Fig. 10 caption (p = 0.9)", quantity: "q-model bottom rho_1", source: qmodel}
  - {key: q_rho_bottom_2, value: 0.44, where: "Fig. 10 caption (p = 0.9)", quantity: "q-model bottom rho_2", source: qmodel}
  - {key: q_rho_bottom_3, value: 0.34, where: "Fig. 10 caption (p = 0.9)", quantity: "q-model bottom rho_3", source: qmodel}
  - {key: top_surface, value: 46.0, precision: 1.0, where: "Sec. VII-A, Fig. 11 caption: around h = 46", quantity: "height of the top surface"}
  - {key: top_w2, value: 1.11, precision: 0.01, where: "Sec. VII-A: <w^2> ~ 1.11 at the top (polydispersity)", quantity: "<w^2> in the topmost full slice"}
  - {key: top_w2_topmost, value: 1.11, precision: 0.01, where: "Sec. VII-A: <w^2> ~ 1.11 at the top (polydispersity)", quantity: "<w^2> in the topmost occupied slice (a second reading)", reading_of: top_w2}
  - {key: relax_depth_w2, value: 10.0, precision: 2.0, where: "Sec. VII-A: bulk value at a depth of ~10 diameters", quantity: "depth where <w^2>-1 reaches 90 % of bulk"}
  - {key: relax_depth_w2_99, value: 10.0, precision: 2.0, where: "Sec. VII-A: bulk value at a depth of ~10 diameters", quantity: "depth where <w^2>-1 reaches 99 % of bulk (a second reading)", reading_of: relax_depth_w2}
  - {key: relax_depth_f2, value: 10.0, precision: 2.0, where: "Sec. VII-A: relaxation over ~10 layers", quantity: "depth where <f^2>-1 reaches 90 % of bulk"}
  - {key: relax_depth_f2_99, value: 10.0, precision: 2.0, where: "Sec. VII-A: relaxation over ~10 layers", quantity: "depth where <f^2>-1 reaches 99 % of bulk (a second reading)", reading_of: relax_depth_f2}
  - {key: q_w2_3d, value: 1.3333, precision: 0, where: "Sec. VII-B: <w^2>^(inf) = 4/3 (fcc)", quantity: "3D q-model <w^2>, deepest 10 % of layers, no injection", source: qmodel}
  - {key: q_w2_2d, value: 1.5, precision: 0, where: "Eq. (qpw), N = 2: (n_c+1)/n_c", quantity: "2D q-model <w^2>, extrapolated t -> inf, no injection", source: qmodel}
  - {key: q_dev10_rel, value: 0.20, precision: 0.05, where: "Sec. VII-C: after 10 layers still ~20 % off", quantity: "|<w^2>^(10) - 4/3| / (4/3), 3D with injection (literal reading)", source: qmodel}
  - {key: q_dev10_rel_2d, value: 0.20, precision: 0.05, where: "Sec. VII-C: after 10 layers still ~20 % off (model not stated)", quantity: "|<w^2>^(10) - 3/2| / (3/2), 2D N=2 with injection", source: qmodel, reading_of: q_dev10_rel}
  - {key: q_dev10_inj, value: 0.20, precision: 0.05, where: "Sec. VII-C: after 10 layers still ~20 % off", quantity: "(4/3 - <w^2>^(10)) / (4/3 - 1), 3D with injection (relative to the fluctuation excess)", source: qmodel, reading_of: q_dev10_rel}
  - {key: q_dev10_width, value: 0.20, precision: 0.05, where: "Sec. VII-C: after 10 layers still ~20 % off", quantity: "1 - sqrt((<w^2>^(10) - 1) / (1/3)), 3D with injection (relative to the width)", source: qmodel, reading_of: q_dev10_rel}
  - {key: q_exp_3d_noinj, value: 1.0, precision: 0, where: "Eq. (pwrelax), d = 3", quantity: "relaxation exponent of <w^2>, 3D, no injection", source: qmodel}
  - {key: q_exp_2d_noinj, value: 0.5, precision: 0, where: "Eq. (pwrelax), d = 2", quantity: "relaxation exponent of <w^2>, 2D, no injection", source: qmodel}
  - {key: q_exp_2d_inj, value: 0.5, precision: 0, where: "Eq. (mapping2), d = 2", quantity: "relaxation exponent of <w^2>, 2D, with injection", source: qmodel}
  - {key: q_exp_2d_inj_finite_t, value: 0.0, precision: 0, where: "Eq. (mapping1), summed at the fit's finite t", quantity: "2D with injection: fitted exponent minus the finite-t prediction", source: qmodel, reading_of: q_exp_2d_inj}
  - {key: pwtails_bulk, value: 1.0, precision: 0, where: "Eq. (pwtails): gamma = alpha <n_c>", quantity: "gamma / (alpha <n_c>), amorphous bulk"}
  - {key: pwtails_bottom, value: 1.0, precision: 0, where: "Eq. (pwtails): gamma = alpha <n_c>", quantity: "gamma / (alpha <n_c>), amorphous bottom"}
