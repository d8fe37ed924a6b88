list(APPEND AFM_SOURCES
  src/contact/contact.cpp
  src/contact/uncertainty.cpp
  src/contact/hamaker.cpp
  src/contact/from_campaign.cpp
  src/contact/asperity.cpp
  src/contact/thesis.cpp
)
