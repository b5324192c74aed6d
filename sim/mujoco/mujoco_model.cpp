// sim/mujoco/mujoco_model.cpp: compiling MJCF from memory (MuJoCo 2.2 VFS) and naming its parts.
#include "sim/mujoco/mujoco_model.hpp"

#include <cstring>
#include <stdexcept>
#include <utility>

namespace hip::sim {
namespace {

constexpr const char* kVfsName = "hipjoint.xml";

int id_of(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("MuJoCo model has no element named '" + name + "'");
  return id;
}

MechanismIndex make_index(const mjModel* m) {
  MechanismIndex x;
  for (int i = 0; i < 3; ++i) {
    x.proximal_body[i] = id_of(m, mjOBJ_BODY, proximal_body_name(i));
    x.distal_body[i] = id_of(m, mjOBJ_BODY, distal_body_name(i));
    const int theta = id_of(m, mjOBJ_JOINT, theta_joint_name(i));
    const int phi = id_of(m, mjOBJ_JOINT, phi_joint_name(i));
    x.theta_qpos[i] = m->jnt_qposadr[theta];
    x.theta_dof[i] = m->jnt_dofadr[theta];
    x.phi_qpos[i] = m->jnt_qposadr[phi];
    x.phi_dof[i] = m->jnt_dofadr[phi];
    x.distal_site[i] = id_of(m, mjOBJ_SITE, distal_site_name(i));
    x.platform_site[i] = id_of(m, mjOBJ_SITE, platform_site_name(i));
  }
  x.platform_body = id_of(m, mjOBJ_BODY, kPlatformBody);
  x.payload_body = mj_name2id(m, mjOBJ_BODY, kPayloadBody);
  const int psi = id_of(m, mjOBJ_JOINT, kPsiJoint);
  x.psi_qpos = m->jnt_qposadr[psi];
  x.psi_dof = m->jnt_dofadr[psi];
  if (m->nv != 7 || m->nq != 7) {
    throw std::runtime_error("MuJoCo hip model: expected 7 hinge joints, got nv = " +
                             std::to_string(m->nv));
  }
  return x;
}

}  // namespace

MujocoModel::MujocoModel(const std::string& mjcf) {
  // mjVFS holds fixed arrays of 2000 file names and pointers: too big for the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kVfsName, static_cast<int>(mjcf.size())) != 0) {
    throw std::runtime_error("MuJoCo VFS: cannot create the in-memory model file");
  }
  const int file = mj_findFileVFS(vfs.get(), kVfsName);
  std::memcpy(vfs->filedata[file], mjcf.data(), mjcf.size());
  char error[1000] = "";
  model_ = mj_loadXML(kVfsName, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (model_ == nullptr) throw std::runtime_error(std::string("MuJoCo model: ") + error);
  data_ = mj_makeData(model_);
  try {
    index_ = make_index(model_);
  } catch (...) {
    mj_deleteData(data_);
    mj_deleteModel(model_);
    throw;
  }
}

MujocoModel::MujocoModel(const model::Parameters<double>& params, const MjcfOptions& options)
    : MujocoModel(mechanism_mjcf(params, options)) {}

MujocoModel::~MujocoModel() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

MujocoModel::MujocoModel(MujocoModel&& o) noexcept
    : model_(std::exchange(o.model_, nullptr)),
      data_(std::exchange(o.data_, nullptr)),
      index_(o.index_) {}

MujocoModel& MujocoModel::operator=(MujocoModel&& o) noexcept {
  if (this != &o) {
    if (data_ != nullptr) mj_deleteData(data_);
    if (model_ != nullptr) mj_deleteModel(model_);
    model_ = std::exchange(o.model_, nullptr);
    data_ = std::exchange(o.data_, nullptr);
    index_ = o.index_;
  }
  return *this;
}

}  // namespace hip::sim
