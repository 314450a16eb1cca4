#include "craned/drivers/registry.hpp"

#include <dlfcn.h>

#include <exception>

#include "craned/drivers/plugin.hpp"

namespace craned::drivers {
namespace {

template <typename Map>
std::vector<std::string> keys_of(const Map& m) {
  std::vector<std::string> out;
  for (const auto& [name, factory] : m) out.push_back(name);
  return out;
}

std::string join(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

template <typename Map, typename Factory>
void add_to(Map& m, DriverKind kind, const std::string& type, Factory factory) {
  if (type.empty())
    throw std::invalid_argument(std::string("empty ") + to_string(kind) + " type name");
  if (!factory)
    throw std::invalid_argument(std::string(to_string(kind)) + " '" + type + "': no factory");
  if (!m.emplace(type, std::move(factory)).second) {
    throw std::invalid_argument(std::string(to_string(kind)) + " '" + type +
                                "' is registered twice");
  }
}

template <typename T, typename Map>
DriverPtr<T> make_from(const Map& m, DriverKind kind, const std::string& type) {
  const auto it = m.find(type);
  if (it == m.end()) {
    throw DriverLoadError(std::string("unknown ") + to_string(kind) + " type '" + type +
                          "' (built in: " + join(keys_of(m)) + ")");
  }
  std::unique_ptr<T> d = it->second();
  if (!d) {
    throw DriverLoadError(std::string(to_string(kind)) + " type '" + type +
                          "': the factory made nothing");
  }
  return adopt_driver(std::move(d));
}

std::string last_dl_error() {
  const char* e = dlerror();
  return e ? e : "unknown dlopen error";
}

template <typename Fn>
Fn find_symbol(void* handle, const std::string& path, const char* name) {
  dlerror();  // clear
  void* sym = dlsym(handle, name);
  if (sym == nullptr) {
    throw DriverLoadError("driver plugin '" + path + "': missing symbol " + name + " (" +
                          last_dl_error() + ")");
  }
  return reinterpret_cast<Fn>(sym);
}

bool is_kind(const Driver& d, DriverKind kind) {
  switch (kind) {
    case DriverKind::kSwingSensor:
      return dynamic_cast<const SwingAngleSensor*>(&d) != nullptr;
    case DriverKind::kRangeScanner:
      return dynamic_cast<const RangeScanner*>(&d) != nullptr;
    case DriverKind::kTrolleyDrive:
      return dynamic_cast<const TrolleyDrive*>(&d) != nullptr;
    case DriverKind::kRopeLengthSensor:
      return dynamic_cast<const RopeLengthSensor*>(&d) != nullptr;
  }
  return false;
}

template <typename T>
DriverPtr<T> load_as(DriverKind kind, const std::string& path) {
  DriverPtr<Driver> d = DriverRegistry::load_plugin(kind, path);
  T* typed = dynamic_cast<T*>(d.get());  // checked by load_plugin already
  DriverDeleter deleter = d.get_deleter();
  d.release();
  return DriverPtr<T>(typed, std::move(deleter));
}

}  // namespace

void DriverRegistry::add_swing_sensor(const std::string& type, SwingSensorFactory f) {
  add_to(swing_sensors_, DriverKind::kSwingSensor, type, std::move(f));
}
void DriverRegistry::add_range_scanner(const std::string& type, RangeScannerFactory f) {
  add_to(range_scanners_, DriverKind::kRangeScanner, type, std::move(f));
}
void DriverRegistry::add_trolley_drive(const std::string& type, TrolleyDriveFactory f) {
  add_to(trolley_drives_, DriverKind::kTrolleyDrive, type, std::move(f));
}
void DriverRegistry::add_rope_length_sensor(const std::string& type, RopeLengthSensorFactory f) {
  add_to(rope_length_sensors_, DriverKind::kRopeLengthSensor, type, std::move(f));
}

bool DriverRegistry::has(DriverKind kind, const std::string& type) const {
  switch (kind) {
    case DriverKind::kSwingSensor:
      return swing_sensors_.count(type) != 0;
    case DriverKind::kRangeScanner:
      return range_scanners_.count(type) != 0;
    case DriverKind::kTrolleyDrive:
      return trolley_drives_.count(type) != 0;
    case DriverKind::kRopeLengthSensor:
      return rope_length_sensors_.count(type) != 0;
  }
  return false;
}

std::vector<std::string> DriverRegistry::types(DriverKind kind) const {
  switch (kind) {
    case DriverKind::kSwingSensor:
      return keys_of(swing_sensors_);
    case DriverKind::kRangeScanner:
      return keys_of(range_scanners_);
    case DriverKind::kTrolleyDrive:
      return keys_of(trolley_drives_);
    case DriverKind::kRopeLengthSensor:
      return keys_of(rope_length_sensors_);
  }
  return {};
}

DriverPtr<SwingAngleSensor> DriverRegistry::make_swing_sensor(const std::string& type) const {
  return make_from<SwingAngleSensor>(swing_sensors_, DriverKind::kSwingSensor, type);
}
DriverPtr<RangeScanner> DriverRegistry::make_range_scanner(const std::string& type) const {
  return make_from<RangeScanner>(range_scanners_, DriverKind::kRangeScanner, type);
}
DriverPtr<TrolleyDrive> DriverRegistry::make_trolley_drive(const std::string& type) const {
  return make_from<TrolleyDrive>(trolley_drives_, DriverKind::kTrolleyDrive, type);
}
DriverPtr<RopeLengthSensor> DriverRegistry::make_rope_length_sensor(const std::string& type) const {
  return make_from<RopeLengthSensor>(rope_length_sensors_, DriverKind::kRopeLengthSensor, type);
}

DriverPtr<Driver> DriverRegistry::load_plugin(DriverKind kind, const std::string& path) {
  void* raw = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (raw == nullptr) {
    throw DriverLoadError("driver plugin '" + path + "': cannot load: " + last_dl_error());
  }
  // From here on the handle is closed when the last owner lets go.
  std::shared_ptr<void> library(raw, [](void* h) { dlclose(h); });

  const auto abi_version = find_symbol<AbiVersionFn>(raw, path, kAbiVersionSymbol);
  const auto create = find_symbol<CreateFn>(raw, path, kCreateSymbol);
  const std::uint32_t version = abi_version();
  if (version != kDriverAbiVersion) {
    throw DriverLoadError("driver plugin '" + path + "': ABI version " + std::to_string(version) +
                          ", craned expects " + std::to_string(kDriverAbiVersion) +
                          " (rebuild the plugin against this craned)");
  }

  Driver* made = nullptr;
  try {
    made = create(to_string(kind));
  } catch (const std::exception& e) {
    throw DriverLoadError("driver plugin '" + path + "': " + kCreateSymbol + "(\"" +
                          to_string(kind) + "\") threw: " + e.what());
  }
  if (made == nullptr) {
    throw DriverLoadError("driver plugin '" + path + "' has no " + to_string(kind) + " driver (" +
                          kCreateSymbol + " returned null)");
  }
  DriverPtr<Driver> d(made, DriverDeleter{std::move(library)});
  if (!is_kind(*d, kind)) {
    throw DriverLoadError("driver plugin '" + path + "': " + kCreateSymbol + "(\"" +
                          to_string(kind) + "\") returned a driver of another kind");
  }
  return d;
}

DriverPtr<SwingAngleSensor> DriverRegistry::load_swing_sensor(const std::string& path) {
  return load_as<SwingAngleSensor>(DriverKind::kSwingSensor, path);
}
DriverPtr<RangeScanner> DriverRegistry::load_range_scanner(const std::string& path) {
  return load_as<RangeScanner>(DriverKind::kRangeScanner, path);
}
DriverPtr<TrolleyDrive> DriverRegistry::load_trolley_drive(const std::string& path) {
  return load_as<TrolleyDrive>(DriverKind::kTrolleyDrive, path);
}
DriverPtr<RopeLengthSensor> DriverRegistry::load_rope_length_sensor(const std::string& path) {
  return load_as<RopeLengthSensor>(DriverKind::kRopeLengthSensor, path);
}

}  // namespace craned::drivers
