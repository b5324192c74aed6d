// sim/mujoco/mujoco_model.hpp: a compiled MuJoCo model of the hip joint (owning mjModel and
// mjData) plus the indices of its named bodies, joints and sites (mechanism_mjcf.hpp).
// The MJCF text is compiled from memory through MuJoCo's virtual file system: no temporary file.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>

#include "firmware/model/parameters.hpp"
#include "sim/mujoco/mechanism_mjcf.hpp"

namespace hip::sim {

// Where each part of the mechanism sits in the compiled model.
struct MechanismIndex {
  std::array<int, 3> proximal_body{};
  std::array<int, 3> distal_body{};
  int platform_body = -1;
  int payload_body = -1;  // -1 without a payload
  std::array<int, 3> theta_qpos{}, theta_dof{};
  std::array<int, 3> phi_qpos{}, phi_dof{};
  int psi_qpos = -1, psi_dof = -1;
  std::array<int, 3> distal_site{};
  std::array<int, 3> platform_site{};
};

class MujocoModel {
 public:
  // Compiles `mjcf`; throws std::runtime_error with MuJoCo's one-line compiler message.
  explicit MujocoModel(const std::string& mjcf);
  // Generates and compiles the mechanism of `params`.
  explicit MujocoModel(const model::Parameters<double>& params, const MjcfOptions& options = {});
  ~MujocoModel();
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;
  MujocoModel(MujocoModel&&) noexcept;
  MujocoModel& operator=(MujocoModel&&) noexcept;

  mjModel* model() { return model_; }
  const mjModel* model() const { return model_; }
  mjData* data() { return data_; }
  const mjData* data() const { return data_; }
  const MechanismIndex& index() const { return index_; }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  MechanismIndex index_{};
};

}  // namespace hip::sim
