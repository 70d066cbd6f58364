/* The up-to-date check of every tool's -u, in one piece.
 *
 * THE RULE
 *   An output is up to date when it exists, is at least as new as every
 *   input, and its "Software" metadata ends with the options stamp of this
 *   run, "[options HASH]": HASH is a 64-bit FNV-1a hash, in hex, of the
 *   options that change the output (each tool writes them as one string).
 *   TIFF/.tx and EXR carry Software (read without OpenImageIO), and so do
 *   the other formats OpenImageIO writes with metadata. A format that
 *   records none (DDS, and PNG until its writer records Software) is never
 *   up to date: it is made again, never skipped wrongly. */
#ifndef TEXKIT_UPTODATE_H
#define TEXKIT_UPTODATE_H

#include "texkit/texkit.h"

#include <stddef.h>

/* " [options HASH]" for these options, into buf (at least 28 bytes): what a
 * tool appends to the options it records. */
void uptodate_stamp(const char *options, char *buf, size_t size);

/* 1 when output is up to date for the inputs and options (the rule above),
 * 0 otherwise (missing, older, other options, no stamp). Logs nothing. */
int uptodate_check(const tk_ctx *ctx, const char *const *inputs, int num_inputs, const char *output,
                   const char *options);

#endif
