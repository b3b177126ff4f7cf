# Reading order of the book. Every chapter is a jupytext MyST notebook in book/.
format: jb-book
root: book/intro
parts:
  - caption: Foundations
    numbered: true
    chapters:
      - file: book/notation
      - file: book/kinematics
  - caption: Paths and guidance
    numbered: true
    chapters:
      - file: book/paths
      - file: book/guidance
      - file: book/model
  - caption: The shape-fitting MPC
    numbered: true
    chapters:
      - file: book/link_errors
      - file: book/mpc_intro
      - file: book/mpc
  - caption: Closed loop and results
    numbered: true
    chapters:
      - file: book/closed_loop
      - file: book/obstacles
      - file: book/table1
      - file: book/estimation
      - file: book/realtime
      - file: book/dynamics
  - caption: Back matter
    chapters:
      - file: book/glossary
      - file: book/bibliography
      - file: book/instructors
      - file: book/benchmark
      - file: book/api
