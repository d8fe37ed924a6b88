list(APPEND AFM_SOURCES
  src/adhesion/baseline.cpp
  src/adhesion/campaign.cpp
  src/adhesion/contact.cpp
  src/adhesion/pulloff.cpp
  src/adhesion/synthetic.cpp
  src/adhesion/stats.cpp
)
