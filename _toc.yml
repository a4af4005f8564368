format: jb-book
root: book/intro
parts:
  - caption: The dissertation, re-run
    chapters:
      - file: notebooks/ch5_1_epa_cycle
