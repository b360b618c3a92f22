#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <akfilc/dds/domain.hpp>

namespace akfilc::dds {

dds_return_t check(dds_return_t rc, const char* what) {
  if (rc < 0) throw DdsError(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

Participant::Participant(int domain_id, const std::string& config_file,
                         const std::string& defaults_xml) {
  const auto id = static_cast<dds_domainid_t>(domain_id);
  std::string config;
  if (!config_file.empty()) {
    std::ifstream in(config_file);
    if (!in) throw DdsError("cannot read the DDS configuration " + config_file);
    std::ostringstream xml;
    xml << in.rdbuf();
    config = xml.str();
  } else if (!defaults_xml.empty()) {
    // What Cyclone would read by itself, after the defaults.
    if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr) config = uri;
  }
  if (!config_file.empty() || !defaults_xml.empty()) {
    // Cyclone takes a list of fragments, the later overriding the earlier.
    if (!defaults_xml.empty()) config = defaults_xml + (config.empty() ? "" : "," + config);
    // The domain must exist before the participant, else Cyclone creates it with its defaults.
    domain_ = dds_create_domain(id, config.c_str());
    if (domain_ == DDS_RETCODE_PRECONDITION_NOT_MET) {
      // The domain exists in this process already (another Participant made it): join it as it
      // is configured; it is deleted with the last participant of its creator.
      domain_ = 0;
    } else if (domain_ < 0) {
      throw DdsError("DDS domain " + std::to_string(domain_id) + " from " +
                     (config_file.empty() ? std::string("Cyclone's defaults and CYCLONEDDS_URI")
                                          : config_file) +
                     ": " + dds_strretcode(domain_));
    }
  }
  participant_ = dds_create_participant(id, nullptr, nullptr);
  if (participant_ < 0) {
    const dds_return_t rc = participant_;
    if (domain_ > 0) dds_delete(domain_);
    throw DdsError("DDS participant on domain " + std::to_string(domain_id) + ": " +
                   dds_strretcode(rc) +
                   (config_file.empty() ? std::string() : " (configuration " + config_file + ")"));
  }
}

Participant::~Participant() {
  // Deleting the participant deletes its topics, readers, writers and conditions.
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
}

const char* topic_name(TopicKind t) noexcept {
  switch (t) {
    case TopicKind::state:
      return "akfilc/state";
    case TopicKind::trial_status:
      return "akfilc/trial_status";
    case TopicKind::loop_stats:
      return "akfilc/loop_stats";
    case TopicKind::trace:
      return "akfilc/trace";
    case TopicKind::command:
      return "akfilc/command";
    case TopicKind::command_reply:
      return "akfilc/command_reply";
  }
  return "?";
}

namespace {

const dds_topic_descriptor_t* descriptor(TopicKind t) noexcept {
  switch (t) {
    case TopicKind::state:
      return &akfilc_dds_ControllerState_desc;
    case TopicKind::trial_status:
      return &akfilc_dds_TrialStatus_desc;
    case TopicKind::loop_stats:
      return &akfilc_dds_LoopStats_desc;
    case TopicKind::trace:
      return &akfilc_dds_TrialTrace_desc;
    case TopicKind::command:
      return &akfilc_dds_Command_desc;
    case TopicKind::command_reply:
      return &akfilc_dds_CommandReply_desc;
  }
  return nullptr;
}

}  // namespace

dds_qos_t* topic_qos(TopicKind t) {
  dds_qos_t* q = dds_create_qos();
  switch (t) {
    case TopicKind::state:
    case TopicKind::trial_status:
    case TopicKind::loop_stats:
      // The current picture: reliable so that no trial's status is lost on a healthy network,
      // transient-local so that a late monitor gets the last sample of every key at once
      // (durability_service history 1 is what a late joiner gets), keep-last so that a reader
      // that stops reading can never make dds_write block.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      break;
    case TopicKind::trace:
      // A few kB per axis and trial, only for plotting: best effort, nothing kept for late joiners.
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::command:
    case TopicKind::command_reply:
      // Each request id is its own instance; a command is for now, never for a late joiner.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
      break;
  }
  return q;
}

dds_entity_t create_topic(dds_entity_t participant, TopicKind t) {
  dds_qos_t* q = topic_qos(t);
  const dds_entity_t topic =
      dds_create_topic(participant, descriptor(t), topic_name(t), q, nullptr);
  dds_delete_qos(q);
  return check(topic, topic_name(t));
}

dds_entity_t create_writer(dds_entity_t participant, TopicKind t) {
  const dds_entity_t topic = create_topic(participant, t);
  dds_qos_t* q = topic_qos(t);
  // Samples of a writer that goes away are not disposed: a monitor still sees the last state.
  dds_qset_writer_data_lifecycle(q, false);
  const dds_entity_t w = dds_create_writer(participant, topic, q, nullptr);
  dds_delete_qos(q);
  return check(w, topic_name(t));
}

dds_entity_t create_reader(dds_entity_t participant, TopicKind t) {
  const dds_entity_t topic = create_topic(participant, t);
  dds_qos_t* q = topic_qos(t);
  const dds_entity_t r = dds_create_reader(participant, topic, q, nullptr);
  dds_delete_qos(q);
  return check(r, topic_name(t));
}

char* dup(const std::string& s) {
  return dds_string_dup(s.c_str());
}

const char* to_string(akfilc_dds_Lifecycle s) noexcept {
  switch (s) {
    case akfilc_dds_INIT:
      return "Init";
    case akfilc_dds_CONNECTING:
      return "Connecting";
    case akfilc_dds_IDLE:
      return "Idle";
    case akfilc_dds_HOMING:
      return "Homing";
    case akfilc_dds_RUNNING:
      return "Running";
    case akfilc_dds_LEARNING:
      return "Learning";
    case akfilc_dds_FINISHED:
      return "Finished";
    case akfilc_dds_FAULT:
      return "Fault";
    case akfilc_dds_STOPPED:
      return "Stopped";
    case akfilc_dds_PAUSED:
      return "Paused";
  }
  return "?";
}

namespace {
struct CommandName {
  const char* name;
  akfilc_dds_CommandKind kind;
};
constexpr CommandName kCommands[] = {{"start", akfilc_dds_START},
                                     {"pause", akfilc_dds_PAUSE},
                                     {"resume", akfilc_dds_RESUME},
                                     {"stop", akfilc_dds_STOP},
                                     {"reset-learning", akfilc_dds_RESET_LEARNING},
                                     {"reset-fault", akfilc_dds_RESET_FAULT}};
}  // namespace

const char* to_string(akfilc_dds_CommandKind k) noexcept {
  for (const auto& c : kCommands) {
    if (c.kind == k) return c.name;
  }
  return "?";
}

bool command_from_string(const std::string& s, akfilc_dds_CommandKind& out) noexcept {
  for (const auto& c : kCommands) {
    if (s == c.name) {
      out = c.kind;
      return true;
    }
  }
  return false;
}

}  // namespace akfilc::dds
