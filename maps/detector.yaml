# Settings of the simulated open-vocabulary detector used for noisy maps (`horti-bench map build
# --mode noisy --detector FILE`). These are the built-in defaults; a file may set any subset, and
# unknown keys are errors. Distances in metres, probabilities per detection.
min_pixels: 150               # a plant must cover this many pixels of a 320x240 mapping frame
max_range_m: 3.5              # plants farther away are not detected
miss_probability: 0.10        # a visible plant is not reported
surface_bias: 1.0             # keep the depth-based estimate's viewpoint error (0 = true centres)
position_noise_m: 0.08        # centroid noise, standard deviation per axis
radius_noise_m: 0.05          # size noise, standard deviation
false_positives_per_frame: 0.02   # one-off spurious detections (Poisson mean per frame)
false_positive_sites: 4       # places where the detector keeps seeing a plant that is not there
site_detection_probability: 0.5
association_gate_m: 0.35      # a detection joins the nearest same-label track within this distance
process_noise_m: 0.01         # Kalman random-walk noise per update
min_observations: 3           # tracks seen fewer times are left out of the map
# confusion[true crop][reported crop]: after the paper's failure analysis (bell pepper and eggplant
# mistaken for each other; red pepper or tomato taken for strawberry, and back).
confusion:
  bell_pepper: {eggplant: 0.025, strawberry: 0.01}
  eggplant: {bell_pepper: 0.025}
  tomato: {strawberry: 0.015}
  strawberry: {tomato: 0.015, bell_pepper: 0.01}
