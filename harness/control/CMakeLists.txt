# Two unity batches of four and three files, in this order, which keeps the two FCL users apart.
horti_library(NAME control
  SRCS arm_controller.cc grid_distance.cc motion.cc navigation.cc
       internal/arm_collision.cc internal/joint_planner.cc planning_grid.cc
  DEPS core scenes sim perception
  PRIVATE_DEPS fcl ompl::ompl octomap::octomap
  UNITY_BATCH_SIZE 4)

horti_test(NAME arm_controller_test SRCS test/arm_controller_test.cc DEPS control)
horti_test(NAME navigation_test SRCS test/navigation_test.cc DEPS control)
horti_test(NAME arm_collision_test SRCS test/arm_collision_test.cc DEPS control fcl
           octomap::octomap)
horti_test(NAME motion_test SRCS test/motion_test.cc DEPS control)
