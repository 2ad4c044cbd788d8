horti_library(NAME control
  SRCS motion.cc navigation.cc planning_grid.cc
  DEPS core scenes sim perception
  PRIVATE_DEPS ompl::ompl)

horti_test(NAME navigation_test SRCS test/navigation_test.cc DEPS control)
