#pragma once
// Declaring a class's copy and move behaviour in one line (after Drake's DRAKE_NO_COPY_... macros).
// A class that holds references or pointers into other objects, or owns a resource, states which
// of the four operations it has, so that no implicitly generated copy or move leaves a dangling
// reference behind.
//
//   class Plant {
//    public:
//     DTMR_NO_COPY_NO_MOVE(Plant);
//     ...

// Neither copyable nor movable (it holds references, or others hold references to it).
#define DTMR_NO_COPY_NO_MOVE(Classname)            \
  Classname(const Classname&) = delete;            \
  Classname& operator=(const Classname&) = delete; \
  Classname(Classname&&) = delete;                 \
  Classname& operator=(Classname&&) = delete

// Movable but not copyable (it owns a resource; moving transfers it).
#define DTMR_MOVE_ONLY(Classname)                  \
  Classname(const Classname&) = delete;            \
  Classname& operator=(const Classname&) = delete; \
  Classname(Classname&&) = default;                \
  Classname& operator=(Classname&&) = default
