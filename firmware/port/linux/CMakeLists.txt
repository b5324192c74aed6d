message(STATUS "port/linux pending")
