/* Status texts, generated from the one list in base.h. */
#include "texkit/base.h"

const char *tk_status_str(tk_status status) {
  switch (status) {
#define TK_STATUS_STR_(name, value, text) \
  case name:                              \
    return text;
    TK_STATUS_LIST(TK_STATUS_STR_)
#undef TK_STATUS_STR_
  }
  return "unknown status";
}

const char *tk_status_name(tk_status status) {
  switch (status) {
#define TK_STATUS_NAME_(name, value, text) \
  case name:                               \
    return #name;
    TK_STATUS_LIST(TK_STATUS_NAME_)
#undef TK_STATUS_NAME_
  }
  return "TK_ERR_UNKNOWN";
}

const char *tk_version(void) { return "0.1.0"; }
