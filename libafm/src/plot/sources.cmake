list(APPEND AFM_SOURCES
  src/plot/gnuplot.cpp
  src/plot/figures.cpp
  src/plot/figures_adhesion.cpp
  src/plot/figures_model.cpp
  src/plot/report.cpp
)
