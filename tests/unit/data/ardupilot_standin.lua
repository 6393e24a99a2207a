-- NOT ArduPilot. A stand-in of the few ArduPilot scripting bindings a toolkit card script uses, for the tests:
-- it runs the script's update callback on a simulated clock, feeds it a scripted switch and attitude, and prints
-- every call the script makes to the autopilot, one per line:
--   OVR <t_ms> <chan> <pwm> <timeout_ms>        SRV_Channels:set_output_pwm_chan_timeout
--   LOG <t_ms> <name> <v1> <v2> ...             logger:write (values after the format strings)
--   TXT <t_ms> <severity> <text>                gcs:send_text
--   MODE <t_ms> <mode>                          vehicle:set_mode
-- Usage: lua5.4 ardupilot_standin.lua SCRIPT END_MS PRESS_MS RELEASE_MS [BANK_AT_MS BANK_DEG] [MODE]
--   the switch (RC channel read by the script) is high from PRESS_MS to RELEASE_MS (comma-separated lists for
--   several presses); the bank angle jumps to
--   BANK_DEG at BANK_AT_MS; the vehicle starts in MODE (default 0, MANUAL). The callback is called at the
--   period it asks for plus a deterministic 0..3 ms jitter (a script is not run on a reliable schedule).

local function numbers(text)
  local out = {}
  for v in string.gmatch(text, "[^,]+") do out[#out + 1] = tonumber(v) end
  return out
end
local script, end_ms, presses, releases = arg[1], tonumber(arg[2]), numbers(arg[3]), numbers(arg[4])
local bank_at_ms, bank_deg = tonumber(arg[5] or "-1"), tonumber(arg[6] or "0")
local mode = tonumber(arg[7] or "0")
local now = 0
local trim = {[4] = 1500, [19] = 1480, [21] = 1520}   -- output PWM of each servo function at the press
local chans = {[4] = 0, [19] = 1, [21] = 3}            -- 0-based output channel of each function

local function emit(...)
  print(table.concat({...}, " "))
end

local Clock = {}
Clock.__index = Clock
function Clock:tofloat() return self.ms end
function Clock:toint() return math.floor(self.ms) end
function millis() return setmetatable({ms = now}, Clock) end

rc = {}
function rc:get_pwm(ch)
  for i = 1, #presses do
    if now >= presses[i] and now < releases[i] then return 1900 end
  end
  return 1100
end

SRV_Channels = {}
function SRV_Channels:find_channel(fn) return chans[fn] end
function SRV_Channels:get_output_pwm(fn) return trim[fn] end
function SRV_Channels:set_output_pwm_chan_timeout(ch, pwm, timeout)
  emit("OVR", now, ch, pwm, timeout)
end

local V3 = {}
V3.__index = V3
function V3:x() return 0.0 end
function V3:y() return 0.0 end
function V3:z() return -9.80665 end
ahrs = {}
function ahrs:get_roll()
  if bank_at_ms >= 0 and now >= bank_at_ms then return math.rad(bank_deg) end
  return 0.0
end
function ahrs:get_pitch() return 0.02 end
function ahrs:airspeed_estimate() return 18.0 end
function ahrs:get_accel() return setmetatable({}, V3) end

vehicle = {}
function vehicle:get_mode() return mode end
function vehicle:set_mode(m) mode = m; emit("MODE", now, m); return true end

logger = {}
function logger:write(name, labels, fmt, units, mult, ...)
  local vals = {}
  for i, v in ipairs({...}) do vals[i] = (math.type(v) == "float") and string.format("%.4f", v) or tostring(v) end
  emit("LOG", now, name, table.concat(vals, " "))
end

gcs = {}
function gcs:send_text(sev, text) emit("TXT", now, sev, (text:gsub("%s", "_"))) end

local chunk = assert(loadfile(script))
local fn, period = chunk()
local k = 0
while now <= end_ms do
  now = now + period + (k % 4)
  k = k + 1
  fn, period = fn()
end
