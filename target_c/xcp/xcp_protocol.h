/* XCP 1.x protocol constants (ASAM MCD-1 XCP): command codes, packet identifiers, error
 * codes, resource bits. Only what this slave implements or answers is listed. */
#ifndef XCP_PROTOCOL_H
#define XCP_PROTOCOL_H

/* Packet identifiers of slave → master packets. */
#define XCP_PID_RES 0xFFu
#define XCP_PID_ERR 0xFEu
#define XCP_PID_EV 0xFDu
#define XCP_PID_SERV 0xFCu

/* Commands (master → slave). */
#define XCP_CMD_CONNECT 0xFFu
#define XCP_CMD_DISCONNECT 0xFEu
#define XCP_CMD_GET_STATUS 0xFDu
#define XCP_CMD_SYNCH 0xFCu
#define XCP_CMD_GET_COMM_MODE_INFO 0xFBu
#define XCP_CMD_GET_ID 0xFAu
#define XCP_CMD_GET_SEED 0xF8u
#define XCP_CMD_UNLOCK 0xF7u
#define XCP_CMD_SET_MTA 0xF6u
#define XCP_CMD_UPLOAD 0xF5u
#define XCP_CMD_SHORT_UPLOAD 0xF4u
#define XCP_CMD_USER 0xF1u
#define XCP_CMD_DOWNLOAD 0xF0u
#define XCP_CMD_SHORT_DOWNLOAD 0xEDu
#define XCP_CMD_SET_CAL_PAGE 0xEBu
#define XCP_CMD_GET_CAL_PAGE 0xEAu
#define XCP_CMD_SET_DAQ_PTR 0xE2u
#define XCP_CMD_WRITE_DAQ 0xE1u
#define XCP_CMD_SET_DAQ_LIST_MODE 0xE0u
#define XCP_CMD_START_STOP_DAQ_LIST 0xDEu
#define XCP_CMD_START_STOP_SYNCH 0xDDu
#define XCP_CMD_GET_DAQ_CLOCK 0xDCu
#define XCP_CMD_GET_DAQ_PROCESSOR_INFO 0xDAu
#define XCP_CMD_GET_DAQ_RESOLUTION_INFO 0xD9u
#define XCP_CMD_GET_DAQ_EVENT_INFO 0xD7u
#define XCP_CMD_FREE_DAQ 0xD6u
#define XCP_CMD_ALLOC_DAQ 0xD5u
#define XCP_CMD_ALLOC_ODT 0xD4u
#define XCP_CMD_ALLOC_ODT_ENTRY 0xD3u

/* Error codes (second byte of an ERR packet). */
#define XCP_ERR_CMD_SYNCH 0x00u
#define XCP_ERR_DAQ_ACTIVE 0x11u
#define XCP_ERR_CMD_UNKNOWN 0x20u
#define XCP_ERR_CMD_SYNTAX 0x21u
#define XCP_ERR_OUT_OF_RANGE 0x22u
#define XCP_ERR_WRITE_PROTECTED 0x23u
#define XCP_ERR_ACCESS_DENIED 0x24u
#define XCP_ERR_ACCESS_LOCKED 0x25u
#define XCP_ERR_PAGE_NOT_VALID 0x26u
#define XCP_ERR_MODE_NOT_VALID 0x27u
#define XCP_ERR_SEGMENT_NOT_VALID 0x28u
#define XCP_ERR_SEQUENCE 0x29u
#define XCP_ERR_DAQ_CONFIG 0x2Au
#define XCP_ERR_MEMORY_OVERFLOW 0x30u
#define XCP_ERR_GENERIC 0x31u
#define XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE 0x33u

/* GET_ID identification types (the ones this slave answers; others: length 0). */
#define XCP_ID_ASCII 0x00u    /* ASCII text: the EPK, in the response */
#define XCP_ID_ASAM_MC2 0x01u /* ASAM-MC2 file name without path and extension */
#define XCP_ID_EPK 0x05u      /* the EPK, uploaded from ADDR_EPK (MTA set there) */
/* GET_ID mode bit 0: the identification is in the response (else: UPLOAD from MTA). */
#define XCP_ID_MODE_IN_RESPONSE 0x01u

/* SET_CAL_PAGE / GET_CAL_PAGE mode bits. */
#define XCP_CAL_PAGE_ECU 0x01u
#define XCP_CAL_PAGE_XCP 0x02u
#define XCP_CAL_PAGE_ALL 0x80u

/* Event codes (second byte of an EV packet). */
#define XCP_EV_SESSION_TERMINATED 0x07u

/* USER_CMD sub-commands of this slave (docs/xcp.md, "Authenticated commands"). 0x01-0x03
 * and 0x07 need the session key of an UNLOCKed session (their answers carry a tag);
 * 0x04-0x06 are answered to any source, connected or not. */
#define XCP_USER_AUTH_DOWNLOAD 0x01u   /* F1 01 n 00 ctr:u32 addr:u32 data[n] tag[16] */
#define XCP_USER_HEARTBEAT 0x02u       /* F1 02 00 00 ctr:u32 tag[16] */
#define XCP_USER_AUTH_DISCONNECT 0x03u /* F1 03 00 00 ctr:u32 tag[16] */
#define XCP_USER_DISARM 0x04u          /* F1 04: no key needed, any source */
#define XCP_USER_HELLO 0x05u           /* F1 05 -> FF challenge[16] keyed connected */
#define XCP_USER_PREEMPT 0x06u         /* F1 06 00 00 tag[16], any source */
#define XCP_USER_AUTH_UPLOAD 0x07u     /* F1 07 n 00 ctr:u32 addr:u32 tag[16] */

/* Resource bits (CONNECT, GET_STATUS, GET_SEED, UNLOCK). */
#define XCP_RES_CAL_PAG 0x01u
#define XCP_RES_DAQ 0x04u
#define XCP_RES_STIM 0x08u
#define XCP_RES_PGM 0x10u

/* Session status bits (GET_STATUS). */
#define XCP_SESSION_DAQ_RUNNING 0x40u

/* DAQ list mode bits (SET_DAQ_LIST_MODE). */
#define XCP_DAQ_MODE_DIRECTION_STIM 0x02u
#define XCP_DAQ_MODE_TIMESTAMP 0x10u
#define XCP_DAQ_MODE_PID_OFF 0x20u

#endif /* XCP_PROTOCOL_H */
