#pragma once
//! \file error.h
//! \brief The engine's exception hierarchy. Bad *data* (holes, non-manifold edges...) is never an
//! error: finding it is the product and it goes into a StageReport. These are for broken
//! preconditions, unreadable files and cancellation.
#include <stdexcept>
#include <string>

namespace engine {

//! Base of every exception the engine throws on purpose.
class Error : public std::runtime_error
{
public:
    using std::runtime_error::runtime_error;
};

//! A broken precondition of an engine call (negative tolerance, out-of-range id, ...).
class InvalidInput : public Error
{
public:
    using Error::Error;
};

//! A file that cannot be read or written: missing, a directory, truncated, lying, malformed.
//! The message names the file and what is wrong, on one line.
class IoError : public Error
{
public:
    using Error::Error;
};

//! Thrown by Progress::throw_if_stopped() when a stop was requested. Inputs are left intact.
class Cancelled : public Error
{
public:
    Cancelled() : Error("cancelled") {}
};

} // namespace engine
