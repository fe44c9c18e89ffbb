// Entries in the baked transfer-function table.
// Keep equal to lumivox_scene::TF_TABLE_LEN (checked by a test).
const TF_TABLE_LEN: u32 = 4096u;
