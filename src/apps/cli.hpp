#pragma once
// What every akf-ilc program does with a bad command line: the program's name, what is wrong,
// the usage text, exit status 2 (the same status as a bad configuration file).

#include <cstdlib>
#include <iostream>
#include <string>

namespace akfilc::apps {

[[noreturn]] inline void usage_exit(const char* program, const std::string& what,
                                    const char* usage) {
  std::cerr << program << ": " << what << "\n" << usage;
  std::exit(2);
}

}  // namespace akfilc::apps
