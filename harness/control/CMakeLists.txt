horti_library(NAME control
  SRCS arm_controller.cc
  DEPS core scenes sim perception
  PRIVATE_DEPS mujoco::mujoco fcl)

horti_test(NAME arm_controller_test SRCS test/arm_controller_test.cc DEPS control mujoco::mujoco)
