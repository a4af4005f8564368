format: jb-book
root: book/intro
parts:
  - caption: The dissertation, re-run
    chapters:
      - file: book/ch1_2_introduction
      - file: notebooks/ch3_system_modelling
        sections:
          - file: notebooks/ch3_dynamics_calibration
          - file: notebooks/ch3_hardware_interface
      - file: notebooks/ch4_parameter_estimation
        sections:
          - file: notebooks/ch4_noise
          - file: notebooks/ch4_throttle_speed_torque
      - file: notebooks/ch4_positivity_rule
      - file: notebooks/ch5_1_epa_cycle
      - file: notebooks/ch5_controller_design
        sections:
          - file: notebooks/ch5_section_6_1_designs
          - file: notebooks/ch5_rounding_explorer
      - file: notebooks/ch6_1_self_tuning
        sections:
          - file: notebooks/ch6_1_campaigns
      - file: notebooks/ch6_2_adaptive_comparison
        sections:
          - file: notebooks/ch6_2_both_cells
      - file: notebooks/ch7_conclusions
      - file: notebooks/ch8_robustness
  - caption: Appendices
    chapters:
      - file: notebooks/appendix_a_regressions
      - file: notebooks/appendix_b_tables
      - file: book/appendix_c_fortran_map
  - caption: Reproduction
    chapters:
      - file: notebooks/scorecard
        sections:
          - file: notebooks/scorecard_rules
          - file: notebooks/scorecard_open
          - file: notebooks/scorecard_ch3_ch4
          - file: notebooks/scorecard_ch5
          - file: notebooks/scorecard_ch6
          - file: notebooks/scorecard_ch6_bands
      - file: notebooks/errata
        sections:
          - file: notebooks/errata_ch3
          - file: notebooks/errata_ch4
          - file: notebooks/errata_ch5
          - file: notebooks/errata_ch6_designs
          - file: notebooks/errata_ch6_results
          - file: notebooks/errata_appendices
  - caption: Toolkit
    chapters:
      - file: notebooks/toolkit_own_data
  - caption: Using this book
    chapters:
      - file: book/run_it_yourself
      - file: book/glossary
      - file: book/notation
      - file: book/bibliography
