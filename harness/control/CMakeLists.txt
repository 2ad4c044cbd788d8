horti_library(NAME control
  SRCS arm_controller.cc grid_distance.cc internal/arm_collision.cc internal/joint_planner.cc motion.cc
       navigation.cc planning_grid.cc
  DEPS core scenes sim perception
  PRIVATE_DEPS fcl ompl::ompl octomap::octomap)

horti_test(NAME arm_controller_test SRCS test/arm_controller_test.cc DEPS control)
horti_test(NAME navigation_test SRCS test/navigation_test.cc DEPS control)
horti_test(NAME arm_collision_test SRCS test/arm_collision_test.cc DEPS control fcl
           octomap::octomap)
horti_test(NAME motion_test SRCS test/motion_test.cc DEPS control)
