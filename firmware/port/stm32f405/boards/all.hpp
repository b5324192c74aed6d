// firmware/port/stm32f405/boards/all.hpp: every board definition, found by name (for the host
// tests of the board data and for tools that list the boards).
#pragma once

#include <array>
#include <string_view>

#include "firmware/port/stm32f405/boards/odrive_v3.hpp"
#include "firmware/port/stm32f405/boards/plain_f405.hpp"

namespace hip::port::boards {

inline constexpr std::array<const Board*, 2> kAll{&odrive_v3, &plain_f405};

constexpr const Board* find(std::string_view name) {
  for (const Board* b : kAll) {
    if (b->name == name) return b;
  }
  return nullptr;
}

}  // namespace hip::port::boards
