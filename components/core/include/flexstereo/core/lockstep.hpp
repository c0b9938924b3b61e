#pragma once
// Lockstep replay: a source that publishes one sample and then waits until the whole process has
// finished with it (dataset_player `lockstep: true`) makes a run of in-process components a function
// of its input, as fast as they take it. "Finished" (quiescent) means every executor of the process is
// idle with nothing queued, and no DDS reader of the process holds a sample it has not taken.
//
// Why that is enough: every writer profile here publishes synchronously, and Fast DDS then delivers to
// readers in the same process inside write(), calling their listener in the writer's thread; a
// listener only posts a drain to its executor. So a sample is always visible as a queued or running
// task, or as an unread sample, from write() until its callback returns, and whatever that callback
// publishes is visible the same way before the callback ends. Readers in other processes are outside
// this view: lockstep_problem() refuses writers that cannot give that guarantee.
#include <chrono>
#include <string>

namespace eprosima::fastdds::dds {
class Publisher;
class Subscriber;
}

namespace flexstereo::core {

class Executor;

namespace lockstep {

/// Executors and participants register themselves while they exist (Executor, Participant).
void add_executor(const Executor* e);
void remove_executor(const Executor* e);
/// A participant's publisher and subscriber (core creates one of each per participant).
void add_participant(eprosima::fastdds::dds::Publisher* pub, eprosima::fastdds::dds::Subscriber* sub);
void remove_participant(eprosima::fastdds::dds::Publisher* pub, eprosima::fastdds::dds::Subscriber* sub);
/// An executor went idle: wakes wait_quiescent().
void notify();

/// True when nothing in the process is in flight; else false and, when `busy` is given, what is
/// (an executor's name or a reader's topic).
bool quiescent(std::string* busy = nullptr);
/// Waits until quiescent() holds twice in a row; false on timeout with `busy` naming what was still
/// working.
bool wait_quiescent(std::chrono::nanoseconds timeout, std::string* busy = nullptr);
/// Empty when lockstep can hold in this process; else why not (a writer that publishes
/// asynchronously, whose intra-process delivery leaves write() before the reader has the sample).
std::string lockstep_problem();

}  // namespace lockstep
}  // namespace flexstereo::core
