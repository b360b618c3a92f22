#pragma once
// What the programs that read a configuration file (akf-ilcd, akf-ilc-sim, akf-ilc-drive-sim) do
// when it is refused: "program: what" on stderr and exit status 2. Apart from cli.hpp so that the
// DDS tools need neither yaml-cpp nor Eigen.

#include <cstdlib>
#include <iostream>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/reference/reference.hpp>

namespace akfilc::apps {

/// `load()`, or exit 2 with "program: what" on a configuration or reference error.
template <typename Load>
auto load_or_exit(const char* program, Load&& load) -> decltype(load()) {
  try {
    return load();
  } catch (const ConfigError& e) {
    std::cerr << program << ": " << e.what() << "\n";
  } catch (const ReferenceError& e) {
    std::cerr << program << ": " << e.what() << "\n";
  }
  std::exit(2);
}

}  // namespace akfilc::apps
