format: jb-book
root: book/intro
parts:
  - caption: The dissertation, re-run
    chapters:
      - file: book/ch1_2_introduction
      - file: notebooks/ch3_system_modelling
      - file: notebooks/ch4_parameter_estimation
      - file: notebooks/ch5_1_epa_cycle
      - file: notebooks/ch5_controller_design
  - caption: Appendices
    chapters:
      - file: notebooks/appendix_a_regressions
      - file: book/appendix_c_fortran_map
  - caption: Reproduction
    chapters:
      - file: notebooks/scorecard
      - file: notebooks/errata
