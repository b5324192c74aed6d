# sim: the other side of the bus (EPOS4 emulator, plant, bus timing, runners). May use firmware
# and hal; never includes the controller's control code in what moves the simulated joint.
hip_subdirs(epos plant mujoco bus identify runner)
