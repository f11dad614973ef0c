// roost's loop functions for ARGoS's foot-bot flocking example: they only
// log. Every `every` ticks (and at tick 0) they write one line to `output`:
// the tick, then x y theta of every foot-bot, in the order of their ids
// (fb0, fb1, ...). scripts/argos/flocking.py computes roost's flocking
// metrics from these lines. Build: see scripts/argos/README.md.
#include <argos3/core/simulator/loop_functions.h>
#include <argos3/core/simulator/simulator.h>
#include <argos3/core/simulator/space/space.h>
#include <argos3/core/utility/configuration/argos_configuration.h>
#include <argos3/plugins/robots/foot-bot/simulator/footbot_entity.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

using namespace argos;

class CFlockingLog : public CLoopFunctions {
public:
   void Init(TConfigurationNode& t_tree) override {
      TConfigurationNode& tLog = GetNode(t_tree, "log");
      std::string strOutput;
      GetNodeAttribute(tLog, "output", strOutput);
      GetNodeAttributeOrDefault(tLog, "every", m_unEvery, m_unEvery);
      m_pFile = std::fopen(strOutput.c_str(), "w");
      if(m_pFile == nullptr) {
         THROW_ARGOSEXCEPTION("cannot write " << strOutput);
      }
      Record(0);
   }

   void PostStep() override {
      UInt32 unTick = GetSpace().GetSimulationClock();
      if(unTick % m_unEvery == 0) Record(unTick);
   }

   void Destroy() override {
      if(m_pFile != nullptr) std::fclose(m_pFile);
      m_pFile = nullptr;
   }

private:
   void Record(UInt32 un_tick) {
      CSpace::TMapPerType& tBots = GetSpace().GetEntitiesByType("foot-bot");
      std::vector<std::pair<UInt32, CFootBotEntity*>> vecBots;
      for(auto& it : tBots) {
         CFootBotEntity* pcBot = any_cast<CFootBotEntity*>(it.second);
         // distribute names them fb0, fb1, ...: the trailing digits.
         const std::string& strId = pcBot->GetId();
         size_t unDigits = strId.find_last_not_of("0123456789") + 1;
         vecBots.emplace_back(std::stoul(strId.substr(unDigits)), pcBot);
      }
      std::sort(vecBots.begin(), vecBots.end(),
                [](const std::pair<UInt32, CFootBotEntity*>& a,
                   const std::pair<UInt32, CFootBotEntity*>& b) { return a.first < b.first; });
      std::fprintf(m_pFile, "%u", un_tick);
      for(auto& b : vecBots) {
         const SAnchor& sAnchor = b.second->GetEmbodiedEntity().GetOriginAnchor();
         CRadians cZ, cY, cX;
         sAnchor.Orientation.ToEulerAngles(cZ, cY, cX);
         std::fprintf(m_pFile, " %.9g %.9g %.9g",
                      sAnchor.Position.GetX(), sAnchor.Position.GetY(), cZ.GetValue());
      }
      std::fprintf(m_pFile, "\n");
   }

   UInt32 m_unEvery = 10;
   std::FILE* m_pFile = nullptr;
};

REGISTER_LOOP_FUNCTIONS(CFlockingLog, "flocking_log")
